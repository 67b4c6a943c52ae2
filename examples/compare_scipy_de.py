"""The project's differential evolution against scipy's on the same general design problem: the humanoid-like
example with 8 free parameters (designs/humanoid-optimize.toml), least peak servo torque over a 40 kg robot's
gait, subject to the gait's validity, W >= 0.6 and a singularity margin. Both call the same score (the
module's DesignProblem.score); scipy runs its default DE (popsize 15, tol 0.01) with the same seed.

    python examples/compare_scipy_de.py
"""

import pathlib
import time

import scipy.optimize

import linkage_rs as lr

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    problem = lr.DesignProblem.from_file(ROOT / "designs" / "humanoid-optimize.toml")
    t0 = time.perf_counter()
    ours = problem.solve()
    t_ours = time.perf_counter() - t0
    evals = [0]

    def score(x):
        evals[0] += 1
        return problem.score(list(x))

    t0 = time.perf_counter()
    theirs = scipy.optimize.differential_evolution(score, problem.bounds, seed=1, polish=True)
    t_theirs = time.perf_counter() - t0
    e_ours = ours["evaluation"]
    e_theirs = problem.evaluate(list(theirs.x))
    print(f"linkage_rs DE: objective {e_ours['objective']:.4f} (feasible {e_ours['feasible']}), "
          f"{ours['evaluations']} evaluations, {t_ours:.2f} s")
    print(f"scipy DE:      objective {e_theirs['objective']:.4f} (feasible {e_theirs['feasible']}), "
          f"{evals[0]} evaluations, {t_theirs:.2f} s")
    print(f"wall time ratio scipy / linkage_rs: {t_theirs / t_ours:.1f}x")


if __name__ == "__main__":
    main()
