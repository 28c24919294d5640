"""Default person-model outputs pinned: a default cohort's trials, probes and comfort stay
bit-identical. Captured in a clean process with one BLAS thread (as a campaign worker runs)
with the person at the default seat (0.94 m). The expected comfort does not depend on where
the person sits (it matched the values captured at the former 1.03 m seat to 9e-16); the
trials and the probes' arm means do, through the robot's energy and the mug's path."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from cohand.campaign.forkserver import BLAS_THREAD_VARS
from experiment.actions import ActionSpace
from experiment.sim.cohort import draw_cohort
from experiment.sim.comfort import expected_comfort

# (person_index, trial, arm, tau_raw, c_cognitive, c_physical, reward, regret)
TRIALS = [
    (
        0,
        1,
        7,
        0.8750210885096574,
        0.5023036901215552,
        0.642359944103919,
        0.47049723121581893,
        0.05733616947589426,
    ),
    (
        0,
        2,
        11,
        0.9698462486082003,
        0.38399520892163735,
        0.06105270618794179,
        0.16504275536136995,
        0.3546636667450165,
    ),
    (
        0,
        3,
        5,
        0.7662898599793,
        0.5321378028243433,
        0.5153197831543163,
        0.4476832324713923,
        0.09089304650760233,
    ),
    (
        1,
        1,
        2,
        1.133547903540024,
        0.4131322170703772,
        0.091352538032617,
        0.2916688515900291,
        0.19424696931208968,
    ),
    (
        1,
        2,
        11,
        0.8846152495178097,
        0.48642826611047985,
        0.6038525770096781,
        0.3801103426587474,
        0.08723020573661766,
    ),
    (
        1,
        3,
        1,
        0.834351451871289,
        0.4671638331042401,
        0.2919438930655899,
        0.3894216039178623,
        0.0938125175991279,
    ),
]

# (person_index, best_arm, arm_means, comfort optimum β, d, Δt, stated_arm)
PERSONS = [
    (
        0,
        2,
        (
            0.4270082917583348,
            0.4462544215976507,
            0.4962639215544046,
            0.488476612441296,
            0.39659685733536537,
            0.40537087504680225,
            0.45087812334640887,
            0.4389277520785103,
            0.16337787881456423,
            0.20223078996117339,
            0.11346402015020483,
            0.1416002548093881,
        ),
        0.5235987755982988,
        0.45,
        5.0,
        2,
    ),
    (
        1,
        5,
        (
            0.35694752480472514,
            0.3920444368234218,
            0.29160998511046005,
            0.31019334812599786,
            0.4426357223680392,
            0.4858569544225497,
            0.39600220259500213,
            0.43478119471016663,
            0.3776383913232785,
            0.42227633090610556,
            0.35811131834584475,
            0.39862674868593206,
        ),
        2.6179938779914944,
        0.3,
        8.0,
        11,
    ),
]

# expected C_cognitive + C_physical per arm of the paper's grid, draw_cohort(4, seed=2)
COMFORT = [
    (
        0.833216114288225,
        0.7914276462545862,
        1.112628381810747,
        1.0499761541365085,
        0.8196150265174669,
        0.7780327284518939,
        1.044351902552709,
        0.984381641602572,
        0.5174625861587789,
        0.48010690182877425,
        0.4500977059767025,
        0.39919036198006247,
    ),
    (
        1.2481318773282384,
        1.087269059093768,
        1.3144303984628016,
        1.153567580228331,
        1.13918176512375,
        1.0035458624384213,
        1.2368302440231562,
        1.1011943413378276,
        0.9276442025999285,
        0.7667813843654581,
        0.8620386802257182,
        0.7011758619912477,
    ),
    (
        1.0340487360198143,
        0.9825114078817099,
        1.2400124494743863,
        1.1729248292900987,
        0.9792266344157732,
        0.9287928691172588,
        1.173848163128767,
        1.1070671903604334,
        0.5624828722894333,
        0.504646665904664,
        0.46370181477493577,
        0.400615188626964,
    ),
    (
        1.2122274700689042,
        1.2122274700689042,
        1.290485476555232,
        1.290485476555232,
        1.2122274700689042,
        1.2122274700689042,
        1.290485476555232,
        1.290485476555232,
        1.2122274700689042,
        1.2122274700689042,
        1.290485476555232,
        1.290485476555232,
    ),
]


_RUN = """
import json
from experiment.campaign.cells import tasks
from experiment.campaign.execute import run_task
from experiment.campaign.spec import parse_spec

spec = parse_spec(
    {
        "campaign": {"arm_probe_trials": 1},
        "policies": [{"name": "ucb1-tuned"}],
        "protocols": [{"label": "p", "trials": 3}],
        "cohorts": [{"label": "c", "size": 2}],
        "replicates": {"seeds": [7]},
    }
)
trials, persons = [], []
keys = ("person_index", "trial", "arm", "tau_raw", "c_cognitive", "c_physical", "reward")
for task in tasks(spec):
    result = run_task(task)
    trials += [[*(r[k] for k in keys), r["regret"]] for r in result.trials]
    persons += [
        [p["person_index"], p["best_arm"], list(p["arm_means"]), p["comfort_optimum_beta"],
         p["comfort_optimum_distance"], p["comfort_optimum_duration"], p["stated_arm"]]
        for p in result.persons
    ]
print(json.dumps({"trials": trials, "persons": persons}))
"""


def test_a_default_cohorts_trials_and_probes_are_unchanged() -> None:
    # Run in a fresh process with one BLAS thread, as a campaign worker is
    # (`cohand.campaign.forkserver.single_thread_blas`): in a process that has already run other
    # tests some results differ in their last bit, and so do they with another BLAS thread
    # count; an earlier campaign test in this process may have set the variables already, so
    # they are set here whatever this process inherited.
    env = {**os.environ, **{var: "1" for var in BLAS_THREAD_VARS}}
    out = subprocess.run(
        [sys.executable, "-c", _RUN],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
        env=env,
    )
    got = json.loads(out.stdout)
    trials = [tuple(r) for r in got["trials"]]
    persons = [(*p[:2], tuple(p[2]), *p[3:]) for p in got["persons"]]
    assert trials == TRIALS
    assert persons == PERSONS


def test_a_default_cohorts_expected_comfort_is_unchanged() -> None:
    space = ActionSpace.paper()
    got = [tuple(float(x) for x in expected_comfort(p, space)) for p in draw_cohort(4, 2)]
    assert got == COMFORT
