"""Closed-form responses of a cantilever of rectangular section (Euler-Bernoulli): the mass
rho b h L and the root bending stress 6 F L / (b h^2) under a tip load F, written as JSON on
stdout. The design study example of docs/examples/study (flexcut study cantilever.toml).

    python3 beam.py B H        # section width and height [m]

Fixed data (assumed for the example): L = 1.0 m, F = 10 kN, steel rho = 7850 kg/m^3.
--fail-above H_MAX exits with status 1 for h > H_MAX (a step that fails for some designs,
as a mesher may, for the study's failure handling).
"""
import json
import sys

L, F, RHO = 1.0, 1.0e4, 7850.0

args = sys.argv[1:]
h_max = None
if "--fail-above" in args:
    i = args.index("--fail-above")
    h_max = float(args[i + 1])
    del args[i:i + 2]
b, h = float(args[0]), float(args[1])
if h_max is not None and h > h_max:
    sys.exit(f"beam.py: section height {h} m above {h_max} m: refused")
print(json.dumps({"mass_kg": RHO * b * h * L, "root_stress_pa": 6.0 * F * L / (b * h * h)}))
