"""PySPH 1.0b2's `pysph.examples.dam_break_2d` (WCSPH: Tait, artificial viscosity, XSPH,
Wendland quintic with h = 1.3 dx) at any spacing: the example sets particle mass and h from its
module's dx = 0.03 whatever --dx says, so this subclass sets m = dx^2 rho0 and h = hdx dx.
Runs under PySPH's own venv (benchmarks/vs_pysph.sh); prints one JSON line: particles,
steps and the stepping loop's wall time (PySPH's "Run took", output off)."""
import json
import time

from pysph.examples import dam_break_2d as example


class MatchedDamBreak(example.DamBreak2D):
    def create_particles(self):
        arrays = super().create_particles()
        for pa in arrays:
            pa.m[:] = self.dx ** 2 * example.ro
            pa.h[:] = self.h
        self.particle_count = sum(pa.get_number_of_particles() for pa in arrays)
        return arrays

    def solve(self):  # the same span as PySPH's "Run took"
        t0 = time.perf_counter()
        super().solve()
        self.stepping_s = time.perf_counter() - t0


if __name__ == "__main__":
    app = MatchedDamBreak()
    app.run()
    print(json.dumps({"code": "PySPH 1.0b2 dam_break_2d (wcsph)", "dx": app.dx,
                      "particles": app.particle_count, "steps": app.solver.count,
                      "wall_s": app.stepping_s,
                      "particle_steps_per_s": app.particle_count * app.solver.count / app.stepping_s}))
