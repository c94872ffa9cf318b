"""Specimens: bonded assemblies, the dense random packer, PFC's genesis, Brazilian disks, and the
shipped input specimens (package data, :mod:`jaxdem.specimens.shipped`)."""
