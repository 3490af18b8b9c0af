"""Per-tick cost of the perception layer: motions, the human worker, scene truth and perceived obstacles.

Run: ``.venv/bin/python benchmarks/bench_perception.py``. Prints median and p99 per call [µs].
"""

from __future__ import annotations

import time

import numpy as np

from pliant.perception.human import HumanWorker
from pliant.perception.motion import Sinusoid, Waypoints
from pliant.perception.scene import ObstacleScene, ObstacleTrack
from pliant.perception.sensor import PerceptionModel

N = 20000
DT = 1e-3


def bench(name: str, fn) -> None:
    for i in range(500):
        fn(i * DT)
    out = np.empty(N)
    clock = time.perf_counter_ns
    for i in range(N):
        t = 0.5 + i * DT
        t0 = clock()
        fn(t)
        out[i] = clock() - t0
    print(f"| {name:<52} | {np.median(out) / 1e3:8.2f} | {np.percentile(out, 99) / 1e3:8.2f} |")


def main() -> None:
    sin = Sinusoid.centered([0.585, 0.091, 0.448], 0.5, [0, 0, -1], 1 / 13.2)
    way = Waypoints([0.0, 2.0, 5.0, 9.0], np.random.default_rng(0).random((4, 3)))
    parked = sin.parked(after=7.0, to=[5.0, 5.0, 5.0], duration=0.5)
    human = HumanWorker(start=(2.6, -1.6), work_position=(0.95, -0.55), reach_target=(0.55, -0.2, 0.85))
    far = [5.0, 5.0, 5.0]
    moves = [Sinusoid.centered([0.5, 0.1 * k, 0.45], 0.5, [0, 0, 1], 0.05).parked(7.0, far) for k in range(3)]
    tracks = [ObstacleTrack(f"s{k}", m, 0.1) for k, m in enumerate(moves)]
    faults = PerceptionModel(rate=30.0, latency=0.1, noise_std=0.01, dropout=0.1, seed=1)
    scene = ObstacleScene(tracks, human, perception=faults)
    scene_1k = ObstacleScene(tracks, human, perception=PerceptionModel(latency=0.1, noise_std=0.01))
    truth = scene.truth(1.0)
    print("| call | median µs | p99 µs |\n|---|---|---|")
    bench("Sinusoid.state(t)", sin.state)
    bench("Waypoints.state(t)", way.state)
    bench("Park(Sinusoid, smooth).state(t)", parked.state)
    bench("HumanWorker.spheres(t) (17 spheres, table)", human.spheres)
    bench("HumanWorker.exact_spheres(t) (pose + FD, reference)", human.exact_spheres)
    bench("ObstacleScene.truth(t) (3 tracks + human + plane)", scene.truth)
    bench("Perception.step, 30 Hz, 100 ms, noise, 10 % drop", lambda t: scene.perception.step(t, truth))
    bench("ObstacleScene.perceived(t), 1 kHz, 100 ms, noise", scene_1k.perceived)


if __name__ == "__main__":
    main()
