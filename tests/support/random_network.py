"""Scenarios of N followers on a random directed graph with a spanning tree rooted at the
leader: the recommended preset's gains and its four arms in turn (bench/lockstep_scale.py,
bench/speed.py, e2e.simulate_threads). Seeded: the same N and seed give the same file."""
import os
import random
import re


def write(src, n, seed, duration, path, substep=None):
    """Writes the scenario to `path` and returns it. `substep`: time.substep (default the preset's)."""
    base = open(os.path.join(src, "deploy/scenarios/paper-example-4.1-recommended.yaml")).read()
    head = base[: base.index("graph:")]
    defaults = base[base.index("follower_defaults:"): base.index("followers:")]
    arms = re.findall(r"  - id: \d+\n((?:    .*\n)+)", base[base.index("followers:"):])
    assert len(arms) == 4, "the recommended preset has four followers"
    rng = random.Random(seed)
    a = [[0] * n for _ in range(n)]
    for i in range(1, n):
        a[i][rng.randrange(i)] = 1  # follower i hears an earlier one: a spanning tree
        if rng.random() < 0.3:
            j = rng.randrange(n)
            if j != i:
                a[i][j] = 1
    b = [1] + [1 if rng.random() < 0.1 else 0 for _ in range(n - 1)]
    text = head.replace("name: paper-example-4.1-recommended", f"name: scale-{n}")
    text = re.sub(r"duration: [0-9.]+", f"duration: {duration:g}", text)
    if substep is not None:
        text = re.sub(r"substep: [0-9.e-]+", f"substep: {substep}", text)
    text += "graph:\n  adjacency:\n" + "".join(f"    - {row}\n" for row in a) + f"  leader_weights: {b}\n"
    text += defaults + "followers:\n"
    text += "".join(f"  - id: {i + 1}\n" + arms[i % 4] for i in range(n))
    text += "output:\n  sample_period: 0.01\n"
    with open(path, "w") as f:
        f.write(text)
    return path
