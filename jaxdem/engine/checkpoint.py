"""Save and restore a model state (PFC's ``model save`` / ``model restore``, YADE's ``O.save``
/ ``O.load``): the whole :class:`~jaxdem.engine.state.State` pytree of a scene — particles,
bonds, free contacts with the jax-md neighbor-list buffers, walls, the energy ledger, the step
counter, ``bad_step`` — in one netCDF file, so that a run continued from it gives the records
of the uninterrupted run bit for bit::

    res = run(scene, n)
    save_state("state.nc", res.scene, res.state)
    ...
    state = load_state("state.nc", res.scene)   # same process: the scene the run ended with
    more = run(res.scene, m, state=state)        # the records n .. n + m of run(scene, n + m)

    scene = checkpoint_scene("state.nc", build_the_scene_again())   # a new process
    more = run(scene, m, state=load_state("state.nc", scene))

The file holds one variable per leaf of the state, named from its tree path
(``.particles.ref`` → ``particles_ref``, ``.walls.shear[1][0]`` → ``walls_shear_1_0``) with the
path itself in the variable's ``tree_path`` attribute, dtype and shape exactly as in the state
(bool leaves as int8 with ``jax_dtype = 'bool'``; 0-d leaves as scalars), and the attributes
``jaxdem_checkpoint`` (the format version), ``tree_structure`` (the tree's description, for
reading), ``n_particles``, ``n_bonds``, ``dim``, ``step``, ``bad_step``, ``neighbor_spec`` and
``neighbor_list`` (the free-contact list's settings and jax-md's static sizes, JSON; absent
without free contacts) and the provenance of every result file.

Only the arrays are stored: the scene (its configuration, parameters, neighbor functions) is
not, and has to be built again by the caller exactly as for the run that saved the state (same
specimen, test, micro-parameters and time step). A state is restored into the tree structure of
that scene's own state, so the non-array metadata of the pytree (jax-md's update and cell-list
functions) comes from the scene, not from the file.

The free-contact list may have grown during the run (:func:`jaxdem.engine.loop.run` enlarges
it when it overflows): the scene the run ended with (``RunResult.scene``) then carries larger
neighbor settings than the scene it started from, and a state saved at the end has larger
buffers. :func:`load_state` needs the scene with the settings the state was saved with — in the
same process ``RunResult.scene``; in a new one the rebuilt scene passed through
:func:`checkpoint_scene`, which gives it the file's settings — and refuses another in one line.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re

import jax
import jax.numpy as jnp
import numpy as np

from jaxdem.common.netcdf import write_netcdf
from jaxdem.common.provenance import provenance
from jaxdem.engine.scene import Scene
from jaxdem.engine.state import State
from jaxdem.physics import neighbors as nbl

__all__ = ["FORMAT_VERSION", "checkpoint_scene", "leaf_name", "load_state", "save_state"]

FORMAT_VERSION = 1
_MARK = "jaxdem_checkpoint"
# the jax-md NeighborList's static sizes that vary with the buffers (the functions do not)
_NBRS_STATIC = ("cell_list_capacity", "max_occupancy", "cell_size")
_RESERVED = ("jaxdem_checkpoint", "tree_structure", "n_particles", "n_bonds", "dim", "step",
             "bad_step", "neighbor_spec", "neighbor_list", "Conventions", "history",
             "jaxdem_version", "jaxdem_commit")


def leaf_name(path) -> str:
    """The netCDF variable name of a leaf at tree ``path`` (from
    ``jax.tree_util.tree_flatten_with_path``): ``keystr`` with every run of characters other
    than letters and digits turned into one underscore (``.walls.shear[1][0]`` →
    ``walls_shear_1_0``). Names never hold two underscores in a row, so the dimension names
    ``<name>__<axis>`` cannot collide with them."""
    return re.sub(r"[^0-9A-Za-z]+", "_", jax.tree_util.keystr(path)).strip("_")


def _leaves(state) -> list[tuple[str, str, object]]:
    """``(name, tree path, leaf)`` of every leaf, in tree order."""
    flat, _ = jax.tree_util.tree_flatten_with_path(state)
    return [(leaf_name(p), jax.tree_util.keystr(p), leaf) for p, leaf in flat]


def _described(treedef) -> str:
    """The tree structure as text, without the memory addresses of its functions."""
    return re.sub(r" at 0x[0-9a-fA-F]+", "", str(treedef))


def _spec_json(spec: nbl.NeighborSpec | None) -> str:
    return json.dumps(None if spec is None else dataclasses.asdict(spec))


def _spec_from_json(text: str) -> nbl.NeighborSpec | None:
    d = json.loads(text)
    if d is None:
        return None
    return nbl.NeighborSpec(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def _nbrs_static(nbrs) -> dict:
    return {k: getattr(nbrs, k) for k in _NBRS_STATIC}


def save_state(path: str | os.PathLike, scene: Scene, state: State, **attrs) -> None:
    """Write ``state`` (a state of ``scene``) to the netCDF file ``path``, atomically
    (:func:`jaxdem.common.netcdf.write_netcdf`): nothing half-written is left as a checkpoint.

    Args:
        path: the file to write (its folder is made when absent; an existing file is
            replaced).
        scene: the scene the state belongs to, with the neighbor settings the state was run
            with (``RunResult.scene``, not the scene the run started from, when its free
            list grew).
        state: the state to save, e.g. ``RunResult.state`` or ``SimulationUnstable.state``
            (a single member, not a stacked batch).
        **attrs: more netCDF attributes (numbers or strings: the stage, the test, the
            setup), kept as given; names of the checkpoint's own attributes are refused.

    Raises:
        ValueError: a state that does not belong to ``scene`` (another leaf layout), an
            attribute name the checkpoint uses itself, or two leaves with one name.
    """
    import xarray as xr

    clash = sorted(set(attrs) & set(_RESERVED))
    if clash:
        raise ValueError(f"save_state: attribute {clash[0]!r} is the checkpoint's own; "
                         "choose another name")
    if np.ndim(state.particles.ref) != 2:
        raise ValueError("save_state: a single state, not a stacked batch (save each member: "
                         "RunResult.state of run_batch)")
    expected = _leaves(scene.state)
    got = _leaves(state)
    if [n for n, _, _ in expected if not n.startswith("free_")] != \
            [n for n, _, _ in got if not n.startswith("free_")]:
        raise ValueError("save_state: the state does not belong to this scene (its leaves "
                         "differ from those of scene.state)")
    if state.free is not None and scene.config.neighbors is not None \
            and state.free.pairs.shape[0] != scene.config.neighbors.capacity:
        raise ValueError(
            f"save_state: the state's free-contact list holds {state.free.pairs.shape[0]} "
            f"slots but the scene's settings {scene.config.neighbors.capacity}: pass the "
            "scene the run ended with (RunResult.scene)")
    variables = {}
    for name, tree_path, leaf in got:
        if name in variables:
            raise ValueError(f"save_state: two leaves are both named {name!r}")
        a = np.asarray(leaf)
        if a.dtype == np.bool_:
            data, jax_dtype = a.astype(np.int8), "bool"
        else:
            data, jax_dtype = a, a.dtype.name
        variables[name] = xr.Variable([f"{name}__{i}" for i in range(a.ndim)], data,
                                      attrs={"tree_path": tree_path, "jax_dtype": jax_dtype})
    p = state.particles
    meta = {
        _MARK: FORMAT_VERSION,
        "tree_structure": _described(jax.tree_util.tree_structure(state)),
        "n_particles": int(p.radius.shape[0]),
        "n_bonds": int(state.bonds.stretch.shape[0]),
        "dim": int(scene.config.dim),
        "step": int(state.step),
        "bad_step": int(state.bad_step),
    }
    if state.free is not None:
        meta["neighbor_spec"] = _spec_json(scene.config.neighbors)
        meta["neighbor_list"] = json.dumps(_nbrs_static(state.free.nbrs))
    ds = xr.Dataset(variables, attrs={**provenance(), **meta, **attrs})
    write_netcdf(ds, path)


def _open(path: str | os.PathLike):
    """The checkpoint's Dataset, loaded and closed; refusals in one line."""
    import xarray as xr

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    if os.path.isdir(path):
        raise ValueError(f"checkpoint {path} is a directory, not a checkpoint file")
    try:
        with xr.open_dataset(path, engine="netcdf4", decode_cf=False, mask_and_scale=False,
                             decode_times=False) as ds:
            ds = ds.load()
    except Exception as e:  # noqa: BLE001 - any reader error: not a netCDF file
        raise ValueError(f"{path} is not a jaxdem checkpoint: not a readable netCDF file "
                         f"({type(e).__name__})") from None
    if _MARK not in ds.attrs:
        raise ValueError(f"{path} is not a jaxdem checkpoint (no {_MARK} attribute: a result, "
                         "assembly or map file?); write one with save_state")
    if int(ds.attrs[_MARK]) != FORMAT_VERSION:
        raise ValueError(f"{path} is a checkpoint of format {int(ds.attrs[_MARK])}; this "
                         f"jaxdem reads format {FORMAT_VERSION}")
    return ds


def _file_spec(path, ds) -> nbl.NeighborSpec | None:
    try:
        return _spec_from_json(ds.attrs["neighbor_spec"]) if "neighbor_spec" in ds.attrs \
            else None
    except (TypeError, ValueError) as e:
        raise ValueError(f"{path}: unreadable neighbor_spec attribute ({e})") from None


def _grown_only(path, spec: nbl.NeighborSpec | None, mine: nbl.NeighborSpec | None) -> bool:
    """Whether the file's neighbor settings ``spec`` differ from the scene's ``mine`` (False
    when they agree), refusing any difference but the grown sizes (capacity, extra)."""
    if spec == mine:
        return False
    if spec is None or mine is None:
        raise ValueError(
            f"{path} does not fit this scene: free contacts "
            f"{'searched' if spec is not None else 'not searched'} in the file, "
            f"{'searched' if mine is not None else 'not searched'} in the scene")
    if dataclasses.replace(spec, capacity=mine.capacity, extra=mine.extra) != mine:
        raise ValueError(f"{path} does not fit this scene: neighbor search expected {mine}, "
                         f"found {spec}")
    return True


def checkpoint_scene(path: str | os.PathLike, scene: Scene) -> Scene:
    """``scene`` with the free-contact settings the checkpoint ``path`` was saved with: the
    scene to continue with, and to pass to :func:`load_state`, when ``scene`` was built anew
    (a new process) and the saved run had enlarged its free-contact list. ``scene`` itself
    when the settings agree (or neither has free contacts).

    Args:
        path: a checkpoint written by :func:`save_state`.
        scene: the scene of the saved run, built again as it was built for that run.

    Returns:
        The scene, its ``config.neighbors`` (capacity, extra candidate slots) and neighbor
        functions those of the file; ``scene.state`` is unchanged.

    Raises:
        ValueError: not a checkpoint, or one whose neighbor search differs from the scene's in
            more than the grown sizes (another specimen or cutoff: another scene).
    """
    ds = _open(path)
    spec = _file_spec(path, ds)
    if not _grown_only(path, spec, scene.config.neighbors):
        return scene
    cfg = dataclasses.replace(scene.config, neighbors=spec)
    return dataclasses.replace(scene, config=cfg, neighbor_fns=nbl.neighbor_fns(spec))


def _template(path, ds, scene: Scene) -> State:
    """The state the file's leaves go into: ``scene.state`` with its jax-md neighbor list
    given the file's static sizes and the update function of the scene's neighbor functions
    (``scene.neighbor_fns``: for a scene whose list grew they are newer than those its
    ``state`` was built with, and they are the ones a run from it uses, so the restored state
    has the very tree structure of the saved one and its compiled chunks are reused)."""
    st = scene.state
    spec, mine = _file_spec(path, ds), scene.config.neighbors
    if _grown_only(path, spec, mine):
        raise ValueError(
            f"{path} was saved with a grown free-contact list (capacity {spec.capacity}, "
            f"extra {spec.extra}; this scene: {mine.capacity}, {mine.extra}): pass the scene "
            "the run ended with (RunResult.scene) or checkpoint_scene(path, scene)")
    if st.free is None or "neighbor_list" not in ds.attrs:
        return st
    try:
        sizes = json.loads(ds.attrs["neighbor_list"])
        sizes = {k: sizes[k] for k in _NBRS_STATIC}
    except (TypeError, ValueError, KeyError) as e:
        raise ValueError(f"{path}: unreadable neighbor_list attribute ({e!r})") from None
    fns = scene.neighbor_fns if scene.neighbor_fns is not None else nbl.neighbor_fns(mine)
    update_fn = fns.update  # what every list of the spec carries (physics.neighbors)
    fc = st.free

    def sized(a, first=None, last=None):  # a leaf's shape and dtype, resized
        shape = tuple(a.shape)
        if first is not None:
            shape = (first, *shape[1:])
        if last is not None:
            shape = (*shape[:-1], last)
        return jax.ShapeDtypeStruct(shape, a.dtype)

    # the buffers sized as the file's settings size them: the free list by its capacity,
    # jax-md's candidates by their static size
    nbrs = dataclasses.replace(fc.nbrs, update_fn=update_fn, **sizes,
                               idx=sized(fc.nbrs.idx, last=sizes["max_occupancy"]))
    return st.set(free=fc.set(pairs=sized(fc.pairs, first=mine.capacity),
                              shear=tuple(sized(x, first=mine.capacity) for x in fc.shear),
                              nbrs=nbrs))


def load_state(path: str | os.PathLike, scene: Scene) -> State:
    """The state saved in ``path`` by :func:`save_state`, restored into the tree structure of
    ``scene.state`` (so the pytree's non-array metadata, jax-md's functions, is the scene's):
    every leaf with the file's values and exactly the dtype and shape it was saved with.

    ``scene`` must be the scene the state belongs to: the same particle and bond counts, walls,
    records and configuration, and the same free-contact settings. A run that enlarged its
    free-contact list ends with a scene of larger settings (``RunResult.scene``) than the one
    it started from; pass that one (same process), or the rebuilt scene through
    :func:`checkpoint_scene` (a new process), and continue with ``run(that_scene, n,
    state=load_state(path, that_scene))``. The continued run gives the same records as the
    uninterrupted one, bit for bit (its step counter goes on from the saved one).

    Args:
        path: a checkpoint written by :func:`save_state`.
        scene: the scene to continue with (see above).

    Returns:
        The state, its leaves as JAX arrays.

    Raises:
        FileNotFoundError: no such file.
        ValueError: in one line naming the file, for a file that is not a checkpoint (another
            netCDF file, or no netCDF file) and for a checkpoint that does not fit ``scene``:
            the first mismatching leaf with its name and the shape and dtype expected and
            found, or the free-contact settings expected and found.
    """
    ds = _open(path)
    template = _template(path, ds, scene)
    flat, treedef = jax.tree_util.tree_flatten_with_path(template)
    names = set()
    leaves = []
    for p, leaf in flat:
        name, tree_path = leaf_name(p), jax.tree_util.keystr(p)
        names.add(name)
        want_shape, want_dtype = tuple(leaf.shape), np.dtype(leaf.dtype)
        if name not in ds.variables:
            raise ValueError(
                f"{path} does not fit this scene: leaf {name} ({tree_path}) expected "
                f"{want_shape} {want_dtype.name}, not found in the file "
                f"({_counts(ds)}; the scene: {scene.n_particles} particles, "
                f"{scene.n_bonds} bonds)")
        v = ds.variables[name]
        found_dtype = "bool" if v.attrs.get("jax_dtype") == "bool" else v.dtype.name
        data = np.asarray(v.values)
        if found_dtype == "bool":
            if data.dtype != np.int8:
                found_dtype = f"bool stored as {data.dtype.name}"
            data = data.astype(bool)
        if data.shape != want_shape or found_dtype != want_dtype.name:
            raise ValueError(
                f"{path} does not fit this scene: leaf {name} ({tree_path}) expected "
                f"{want_shape} {want_dtype.name}, found {data.shape} "
                f"{found_dtype} ({_counts(ds)}; the scene: {scene.n_particles} particles, "
                f"{scene.n_bonds} bonds)")
        leaves.append(jnp.asarray(data))
    extra = [n for n in ds.data_vars if n not in names]
    if extra:
        raise ValueError(f"{path} does not fit this scene: leaf {extra[0]} "
                         f"({ds.variables[extra[0]].attrs.get('tree_path', '?')}) of the file "
                         "has no place in the scene's state (another configuration: records, "
                         "walls, free contacts?)")
    return treedef.unflatten(leaves)


def _counts(ds) -> str:
    return (f"the file: {int(ds.attrs.get('n_particles', -1))} particles, "
            f"{int(ds.attrs.get('n_bonds', -1))} bonds")
