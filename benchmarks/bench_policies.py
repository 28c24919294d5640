"""Cost of one select + update per policy, in microseconds (12 arms, after the priming round).

Run from the repository root: ``python -m benchmarks.bench_policies``.
"""

from __future__ import annotations

import time

import numpy as np

from experiment.policies import POLICIES, make_policy


def bench_policies(n_arms: int = 12, n_steps: int = 2000, seed: int = 0) -> list[tuple[str, float]]:
    """(policy name, µs per select + update) for every registered policy, default parameters.

    Rewards are drawn beforehand (arm j pays around (j + 1)/(K + 1) with sd 0.1, clipped to
    [0, 1]) so that only the policy is timed.
    """
    rng = np.random.Generator(np.random.PCG64(seed))
    centres = (np.arange(n_arms) + 1.0) / (n_arms + 1.0)
    table = np.clip(rng.normal(centres, 0.1, size=(n_steps, n_arms)), 0.0, 1.0).tolist()
    results: list[tuple[str, float]] = []
    for name in POLICIES:
        policy = make_policy(name, n_arms, seed=seed)
        while policy.is_priming:
            arm = policy.select()
            policy.update(arm, table[0][arm])
        start = time.perf_counter()
        for row in table:
            arm = policy.select()
            policy.update(arm, row[arm])
        elapsed = time.perf_counter() - start
        results.append((name, elapsed / n_steps * 1e6))
    return results


def main() -> None:
    print("policy            µs per select+update (12 arms)")
    for name, micros in bench_policies():
        print(f"{name:<17} {micros:8.1f}")


if __name__ == "__main__":
    main()
