"""Perception: extractions per second, and our numpy Hough against two library ones.

Local maps are seeded synthetic 360-degree turns inside the 15 oriented patterns with the
default sensor model (:mod:`tbmap.perception.synthetic`), robot up to 0.1 m off the cell
centre, at three densities (about 200, 650 and 2,000 points). Each Hough detector feeds
the same downstream steps (:func:`tbmap.perception.extract` with ``lines=``), so the
accuracy columns compare the detectors only; maps beyond ``max_points`` (800) are thinned
first for all of them, as :func:`~tbmap.perception.extract` does:

- ``numpy``: :func:`tbmap.perception.hough_lines` (vote withdrawal + NMS), the default;
- ``skimage``: ``skimage.transform.hough_line`` on the points rasterised at the same rho
  step, peaks by ``hough_line_peaks`` (its own NMS);
- ``opencv``: ``cv2.HoughLinesPointSet`` on the points (no NMS: it returns the top bins,
  so it is asked for three times as many lines and the segment step drops duplicates).

The library detectors are optional (``pip install -e '.[bench]'``); missing ones are
reported and skipped. Run: ``python -m benchmarks perception [--quick]``.
"""

from __future__ import annotations

import functools
import math
import statistics
import time
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from tbmap.perception import HoughLine, PerceptionParams, extract, hough_lines
from tbmap.perception.hough import THETA_MIN_RAD
from tbmap.perception.synthetic import PATTERN_NAMES, pattern_labels, synthetic_local_map

Detector = Callable[[NDArray[np.float64], PerceptionParams], Sequence[HoughLine]]

PARAMS = PerceptionParams()


def _normalised(rho: float, theta: float, votes: int) -> HoughLine:
    # fold theta into [THETA_MIN, THETA_MIN + pi); theta + pi is the same line, -rho
    while theta < THETA_MIN_RAD:
        theta += math.pi
        rho = -rho
    while theta >= THETA_MIN_RAD + math.pi:
        theta -= math.pi
        rho = -rho
    return HoughLine(rho, theta, votes)


def _numpy(points: NDArray[np.float64], params: PerceptionParams) -> Sequence[HoughLine]:
    return hough_lines(points, params=params)


def _skimage() -> Detector | None:
    try:
        from skimage.transform import hough_line, hough_line_peaks
    except ImportError:
        return None
    count = round(math.pi / PARAMS.theta_step_rad)
    angles = -math.pi / 2 + np.arange(count) * (math.pi / count)

    def detect(points: NDArray[np.float64], params: PerceptionParams) -> Sequence[HoughLine]:
        step = params.rho_step_m
        low = points.min(axis=0)
        cells = np.floor((points - low) / step).astype(np.intp)
        image = np.zeros((cells[:, 1].max() + 1, cells[:, 0].max() + 1), dtype=bool)
        image[cells[:, 1], cells[:, 0]] = True
        accumulator, thetas, dists = hough_line(image, theta=angles)
        votes, found_thetas, found_dists = hough_line_peaks(
            accumulator,
            thetas,
            dists,
            min_distance=max(1, round(params.nms_rho_m / step)),
            min_angle=max(1, round(params.nms_theta_rad / (math.pi / count))),
            threshold=params.min_votes // 2,
            num_peaks=params.max_lines,
        )
        lines = []
        for vote, theta, dist in zip(votes, found_thetas, found_dists, strict=True):
            # pixel centres: x = low + (col + 0.5) step
            rho = (dist + 0.5 * (math.cos(theta) + math.sin(theta))) * step
            rho += low[0] * math.cos(theta) + low[1] * math.sin(theta)
            lines.append(_normalised(float(rho), float(theta), int(vote)))
        return lines

    return detect


def _opencv() -> Detector | None:
    try:
        import cv2
    except ImportError:
        return None
    cv2.setNumThreads(1)

    def detect(points: NDArray[np.float64], params: PerceptionParams) -> Sequence[HoughLine]:
        reach = float(np.abs(points).max()) + params.rho_step_m
        found = cv2.HoughLinesPointSet(
            points.astype(np.float32).reshape(-1, 1, 2),
            3 * params.max_lines,
            params.min_votes,
            -reach,
            reach,
            params.rho_step_m,
            0.0,
            math.pi,
            params.theta_step_rad,
        )
        if found is None:
            return []
        return [
            _normalised(float(rho), float(theta), int(votes))
            for votes, rho, theta in found.reshape(-1, 3)
        ]

    return detect


def _maps(count: int, n_readings: int, seed: int) -> list[tuple[str, NDArray[np.float64]]]:
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(count)]
    maps = []
    for index, rng in enumerate(rngs):
        name = PATTERN_NAMES[index % len(PATTERN_NAMES)]
        x, y = rng.uniform(-0.1, 0.1, 2)
        points = synthetic_local_map(
            name, robot_xy=(float(x), float(y)), n_readings=n_readings, rng=rng
        )
        maps.append((name, points))
    return maps


def _thin(points: NDArray[np.float64]) -> NDArray[np.float64]:
    # extract() thins dense maps to max_points before its Hough: every detector gets that
    stride = math.ceil(points.shape[0] / PARAMS.max_points)
    return points if stride == 1 else np.ascontiguousarray(points[::stride])


def _hough_all(detector: Detector, maps: list[tuple[str, NDArray[np.float64]]]) -> None:
    for _, points in maps:
        detector(_thin(points), PARAMS)


def _extract_all(detector: Detector, maps: list[tuple[str, NDArray[np.float64]]]) -> None:
    for _, points in maps:
        thin = _thin(points)
        extract(thin, lines=detector(thin, PARAMS))


def _rate(work: Callable[[], object], items: int, repeats: int) -> float:
    # CPU time of this process: the machine is shared, and wall time would count the
    # other processes' turns too
    times = []
    for _ in range(repeats):
        start = time.process_time()
        work()
        times.append(time.process_time() - start)
    return items / statistics.median(times)


def _accuracy(
    maps: list[tuple[str, NDArray[np.float64]]], detector: Detector
) -> tuple[float, float]:
    exact = 0
    hits = wrong = missed = 0
    for name, points in maps:
        thin = _thin(points)
        labels = extract(thin, lines=detector(thin, PARAMS)).labels
        truth = pattern_labels(name)
        exact += labels == truth
        hits += len(labels & truth)
        wrong += len(labels - truth)
        missed += len(truth - labels)
    f1 = 2 * hits / max(1, 2 * hits + wrong + missed)
    return exact / len(maps), f1


def run(quick: bool) -> None:
    """Print extraction rates per map size and the detectors' accuracy and speed."""
    detectors: dict[str, Detector | None] = {
        "numpy": _numpy,
        "skimage": _skimage(),
        "opencv": _opencv(),
    }
    for name, detector in detectors.items():
        if detector is None:
            print(f"({name}: not installed, skipped; pip install -e '.[bench]')")
    available = {name: d for name, d in detectors.items() if d is not None}
    repeats = 3 if quick else 7
    per_size = 30 if quick else 150
    print("extractions per second of CPU time (median of runs), one core:\n")
    header = "| readings | points | numpy exact | " + " | ".join(
        f"{name} hough/s | {name} extract/s" for name in available
    )
    print(header + " |")
    print("|" + "---|" * (3 + 2 * len(available)))
    for n_readings in (300, 1000, 3000):
        maps = _maps(per_size, n_readings, seed=n_readings)
        points_mean = statistics.mean(p.shape[0] for _, p in maps)
        exact, _ = _accuracy(maps, _numpy)
        cells = [f"{n_readings}", f"{points_mean:.0f}", f"{exact:.3f}"]
        for detector in available.values():
            hough = _rate(functools.partial(_hough_all, detector, maps), len(maps), repeats)
            full = _rate(functools.partial(_extract_all, detector, maps), len(maps), repeats)
            cells += [f"{hough:.0f}", f"{full:.0f}"]
        print("| " + " | ".join(cells) + " |")
    count = 150 if quick else 540
    maps = _maps(count, 1000, seed=20261214)
    print(f"\naccuracy on {count} noisy local maps (1000 readings), same downstream steps:\n")
    print("| detector | exact label sets | label F1 | extract/s | ratio to numpy |")
    print("|---|---|---|---|---|")
    base = None
    for name, detector in available.items():
        exact, f1 = _accuracy(maps, detector)
        rate = _rate(
            functools.partial(_extract_all, detector, maps), len(maps), max(1, repeats // 2)
        )
        base = base or rate
        print(f"| {name} | {exact:.3f} | {f1:.3f} | {rate:.0f} | {rate / base:.2f} |")
