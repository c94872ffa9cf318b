"""The physics laws: vector geometry, point contacts (Eqs. 2–3), the softening parallel bond
(Eqs. 4–11), walls, neighbor search, particle state, the central-difference integrator with
local damping, and the micro-parameters (Table 2.1)."""
