"""§7.4 of the thesis: ReCon with an optimisation criterion (Rover: minimise communication cost,
DriverLog: minimise fuel used), proving optimality within the budget. Same options as
bench/recon_scaling.py; --optimise is on.

    python bench/recon_optimise.py --smoke
    python bench/recon_optimise.py --timeout 10       # target: optimum proven for every case up to 50 actions
"""

from __future__ import annotations

from recon_scaling import main

if __name__ == "__main__":
    raise SystemExit(main(optimise_default=True))
