"""A simulated home like the paper's Fig. 4, so that learning can score itself against known places.

Generative story (every draw from one seeded generator):

1. *The home* (about 10 m x 7 m): nine places, each a piece of furniture and the pose in front of it from
   which a person would name it ("the front of the sink"). Each place holds COCO objects with
   place-specific expected counts (``PLACES``); a cup is typical of the dining table, the sink and the
   living table, a bottle of the sink, the trash box and the refrigerator. Instances are drawn
   (Poisson, at least one of the place's first object) and scattered around the furniture (sd 0.35 m).
2. *The trajectory*: the robot visits places in random order (never the same twice running). At a place it
   dwells for 15-40 steps, each a pose drawn around the front pose (sd 0.25 m, heading sd 20 deg). Between
   places it drives in a straight line, one step every 0.3 m, heading along the way; those steps have no
   place (``place`` null) and no words.
3. *Localisation*: the logged pose is the true pose plus N(0, 5 cm) per axis and N(0, 3 deg) of heading.
4. *The camera* (58 deg field of view, 0.3-5 m range, from the true pose) sees each instance inside its
   field with probability 0.9 exp(-d / 5); the label is confused with a similar class with probability
   0.08 (cup/bowl, couch/chair, tv/laptop, microwave/oven, ...) and with any COCO class with probability
   0.02; false positives (Poisson, 0.2 a frame) are uniform over COCO at a depth U(0.5, 4.5) m; depths
   carry 5 % noise. Objects are written as ``[{"label", "depth"}]``.
5. *Words*: 10 % of the dwell steps carry the place's name, "the front of <furniture>".
"""

from __future__ import annotations

import math

import numpy as np

COCO = [
    "person", "bicycle", "car", "motorcycle", "airplane", "bus", "train", "truck", "boat", "traffic light",
    "fire hydrant", "stop sign", "parking meter", "bench", "bird", "cat", "dog", "horse", "sheep", "cow",
    "elephant", "bear", "zebra", "giraffe", "backpack", "umbrella", "handbag", "tie", "suitcase", "frisbee",
    "skis", "snowboard", "sports ball", "kite", "baseball bat", "baseball glove", "skateboard", "surfboard",
    "tennis racket", "bottle", "wine glass", "cup", "fork", "knife", "spoon", "bowl", "banana", "apple",
    "sandwich", "orange", "broccoli", "carrot", "hot dog", "pizza", "donut", "cake", "chair", "couch",
    "potted plant", "bed", "dining table", "toilet", "tv", "laptop", "mouse", "remote", "keyboard",
    "cell phone", "microwave", "oven", "toaster", "sink", "refrigerator", "book", "clock", "vase",
    "scissors", "teddy bear", "hair drier", "toothbrush",
]  # fmt: skip

# name: (furniture centre, front pose (x, y, heading), expected instances per COCO class, first = anchor)
PLACES: dict[str, tuple[tuple[float, float], tuple[float, float, float], dict[str, float]]] = {
    "dining table": ((2.2, 4.6), (2.2, 3.6, math.pi / 2),
                     {"dining table": 1, "chair": 3, "bowl": 2, "cup": 2, "fork": 1, "spoon": 1}),
    "tv": ((8.6, 6.6), (8.6, 5.6, math.pi / 2), {"tv": 1, "remote": 1, "potted plant": 1, "clock": 0.6}),
    "trash box": ((0.4, 2.6), (1.4, 2.6, math.pi), {"bottle": 2, "chair": 1, "cup": 1, "handbag": 0.5}),
    "microwave rack": ((3.9, 6.7), (3.9, 5.8, math.pi / 2),
                       {"microwave": 1, "oven": 1, "toaster": 1, "bowl": 1}),
    "sink": ((0.4, 6.0), (1.3, 6.0, math.pi), {"sink": 1, "cup": 2, "bottle": 2, "knife": 1, "bowl": 1}),
    "bookshelf": ((5.8, 0.3), (5.8, 1.3, -math.pi / 2),
                  {"book": 6, "potted plant": 1, "clock": 1, "vase": 1}),
    "refrigerator": ((5.4, 6.7), (5.4, 5.8, math.pi / 2),
                     {"refrigerator": 1, "bottle": 1, "apple": 1, "banana": 1}),
    "living table": ((8.2, 3.4), (8.2, 2.5, math.pi / 2), {"cup": 1, "laptop": 1, "remote": 1, "book": 1}),
    "sofa": ((9.7, 1.6), (8.8, 1.6, 0.0),
             {"couch": 1, "teddy bear": 1, "cell phone": 1, "potted plant": 0.5}),
}  # fmt: skip

CONFUSIONS = {
    "cup": ["bowl", "wine glass", "vase"], "bowl": ["cup"], "couch": ["chair", "bed"], "chair": ["couch"],
    "tv": ["laptop"], "laptop": ["tv", "keyboard"], "microwave": ["oven", "toaster"], "oven": ["microwave"],
    "toaster": ["microwave"], "bottle": ["vase", "wine glass"], "book": ["cell phone"],
    "remote": ["cell phone"], "refrigerator": ["oven"], "dining table": ["bench"],
    "potted plant": ["vase", "broccoli"],
}  # fmt: skip

FIELD_OF_VIEW = math.radians(58)
RANGE = (0.3, 5.0)
WORD_RATE = 0.10


def phrase(place: str) -> str:
    return f"the front of {place}"


def true_objects(place: str, k: int = 3) -> list[str]:
    """The simulator's truth for Table 3: the k classes with the highest expected counts at the place."""
    frequencies = PLACES[place][2]
    return sorted(frequencies, key=lambda label: -frequencies[label])[:k]


def _instances(rng: np.random.Generator) -> list[tuple[str, np.ndarray]]:
    out = []
    for centre, _, frequencies in PLACES.values():
        for rank, (label, mean) in enumerate(frequencies.items()):
            count = max(int(rng.poisson(mean)), 1 if rank == 0 else 0)
            spread = 0.0 if rank == 0 else 0.35
            out.extend((label, np.asarray(centre) + rng.normal(0, spread, 2)) for _ in range(count))
    return out


def _trajectory(rng: np.random.Generator, n_steps: int) -> list[tuple[np.ndarray, str | None]]:
    names = list(PLACES)
    poses: list[tuple[np.ndarray, str | None]] = []
    current = None
    while len(poses) < n_steps:
        choice = names[rng.integers(len(names))] if current is None else current
        while choice == current:
            choice = names[rng.integers(len(names))]
        front = np.asarray(PLACES[choice][1])
        if current is not None:
            start = poses[-1][0]
            leg = front[:2] - start[:2]
            heading = math.atan2(leg[1], leg[0])
            for k in range(1, int(np.linalg.norm(leg) / 0.3)):
                poses.append((np.array([*(start[:2] + leg * k * 0.3 / np.linalg.norm(leg)), heading]), None))
        for _ in range(int(rng.integers(15, 41))):
            pose = front + np.array([*rng.normal(0, 0.25, 2), rng.normal(0, math.radians(20))])
            poses.append((pose, choice))
        current = choice
    return poses[:n_steps]


def _observe(rng: np.random.Generator, pose: np.ndarray, instances) -> list[dict]:
    seen = []
    for label, where in instances:
        offset = where - pose[:2]
        depth = float(np.hypot(*offset))
        bearing = math.atan2(offset[1], offset[0]) - pose[2]
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        if not (RANGE[0] <= depth <= RANGE[1] and abs(bearing) <= FIELD_OF_VIEW / 2):
            continue
        if rng.random() > 0.9 * math.exp(-depth / 5.0):
            continue
        roll = rng.random()
        if roll < 0.08 and label in CONFUSIONS:
            label = CONFUSIONS[label][rng.integers(len(CONFUSIONS[label]))]
        elif roll < 0.10:
            label = COCO[rng.integers(len(COCO))]
        seen.append({"label": label, "depth": round(max(depth * (1 + rng.normal(0, 0.05)), 0.05), 3)})
    for _ in range(rng.poisson(0.2)):
        seen.append({"label": COCO[rng.integers(len(COCO))], "depth": round(float(rng.uniform(0.5, 4.5)), 3)})
    return seen


def simulate_home(
    n_steps: int = 2000, seed: int = 0, word_rate: float = WORD_RATE
) -> tuple[list[dict], dict]:
    """Steps (dicts in the JSONL step format, with their true ``place``) and the simulator's truth."""
    rng = np.random.default_rng(seed)
    instances = _instances(rng)
    steps = []
    for t, (pose, place) in enumerate(_trajectory(rng, n_steps)):
        logged = pose + np.array([*rng.normal(0, 0.05, 2), rng.normal(0, math.radians(3))])
        heading = math.atan2(math.sin(logged[2]), math.cos(logged[2]))
        words = [phrase(place)] if place is not None and rng.random() < word_rate else None
        steps.append({
            "t": t, "x": round(float(logged[0]), 4), "y": round(float(logged[1]), 4),
            "theta": round(heading, 4),
            "objects": _observe(rng, pose, instances), "words": words, "place": place,
        })  # fmt: skip
    truth = {
        "seed": seed,
        "places": {
            name: {
                "phrase": phrase(name),
                "front_pose": [float(v) for v in front],
                "furniture": list(centre),
                "objects": true_objects(name),
                "expected_counts": frequencies,
            }
            for name, (centre, front, frequencies) in PLACES.items()
        },
        "instances": [{"label": label, "x": float(p[0]), "y": float(p[1])} for label, p in instances],
    }
    return steps, truth
