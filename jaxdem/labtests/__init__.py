"""Numerical laboratory tests: the shared loading, set-up and result layer, and one module per
test (uniaxial and confined compression/tension, the Brazilian disk)."""
