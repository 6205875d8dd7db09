"""Memory of repeated resets: resident set size before and after N resets of one scene.

    python benchmarks/reset_memory.py [--scene paper-9] [--resets 2000] [--warmup 20]

Builds one ``SelfDiscoverEnv`` on the scene, resets it ``--warmup`` times (allocator pools, caches),
reads the resident set size (RSS, from ``/proc/self/statm``; Linux only), resets ``--resets`` more times
(seeds 0, 1, ...) and prints RSS before and after, the growth and the growth per reset. Progress is
printed every 10% of the resets. Target: 2000 resets of paper-9 grow RSS by under 5 MB.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from selfdisc_gym.env import SelfDiscoverEnv


def rss_mb() -> float:
    """Resident set size of this process (MB)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def measure(scene: str, resets: int, warmup: int = 20, progress: bool = False) -> tuple[float, float]:
    """RSS (MB) after ``warmup`` resets and after ``resets`` more of ``scene``."""
    env = SelfDiscoverEnv(scene=scene)
    try:
        for i in range(warmup):
            env.reset(seed=i)
        before = rss_mb()
        t0 = time.perf_counter()
        step = max(1, resets // 10)
        for i in range(resets):
            env.reset(seed=i)
            if progress and (i + 1) % step == 0:
                print(f"  {i + 1}/{resets} resets, RSS {rss_mb():.1f} MB, {time.perf_counter() - t0:.0f} s", flush=True)
        return before, rss_mb()
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="paper-9")
    parser.add_argument("--resets", type=int, default=2000)
    parser.add_argument("--warmup", type=int, default=20)
    args = parser.parse_args(argv)
    if args.resets < 1 or args.warmup < 0:
        parser.error(f"--resets must be >= 1 and --warmup >= 0, got {args.resets} and {args.warmup}")
    if not os.path.exists("/proc/self/statm"):
        print("needs /proc/self/statm (Linux)", file=sys.stderr)
        return 2
    before, after = measure(args.scene, args.resets, args.warmup, progress=True)
    grown = after - before
    print(f"scene {args.scene}: {args.resets} resets after {args.warmup} warm-up resets")
    print(f"RSS before {before:.1f} MB, after {after:.1f} MB, growth {grown:.2f} MB")
    print(f"growth per reset {1024 * grown / args.resets:.2f} kB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
