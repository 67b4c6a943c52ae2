"""The project's differential evolution against scipy's on the same general design problem: the humanoid-like
example with 8 free parameters (designs/humanoid-optimize.toml), least peak servo torque over a 40 kg robot's
gait, subject to the gait's validity, W >= 0.6 and a singularity margin. scipy calls the module's
DesignProblem.score, the same score DesignProblem.solve minimises, and runs its default DE (popsize 15,
tol 0.01, one worker, L-BFGS-B polish) with the same seed. The two runs take turns in each round; the ratio is
taken within a round.

    python examples/compare_scipy_de.py [--rounds 3]
"""

import argparse
import pathlib
import statistics
import time

import scipy.optimize

import linkage_rs as lr

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="rounds of both runs (default 3)")
    rounds = parser.parse_args().rounds
    problem = lr.DesignProblem.from_file(ROOT / "designs" / "humanoid-optimize.toml")
    ratios = []
    for r in range(rounds):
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
        ratios.append(t_theirs / t_ours)
        print(f"round {r + 1}: linkage_rs DE objective {e_ours['objective']:.4f} N m (feasible {e_ours['feasible']}), "
              f"{ours['evaluations']} evaluations, {t_ours:.2f} s; scipy DE objective {e_theirs['objective']:.4f} N m "
              f"(feasible {e_theirs['feasible']}), {evals[0]} evaluations, {t_theirs:.2f} s; ratio {ratios[-1]:.1f}x")
    print(f"wall time ratio scipy / linkage_rs: smallest {min(ratios):.1f}x, median {statistics.median(ratios):.1f}x, "
          f"largest {max(ratios):.1f}x over {rounds} rounds")


if __name__ == "__main__":
    main()
