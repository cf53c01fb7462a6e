"""Node grouping and case dispatch for layouts one machine cannot start, without MPI (a fake channel)."""

import socket
from collections import deque

import pytest

from coupling.campaign.config import load_campaign
from coupling.campaign.process import Outcome
from coupling.campaign.scheduler import Dispatcher, plan_groups
from coupling.dem.runner import command

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"


@pytest.mark.parametrize(
    ("nodes", "per_case", "leaders", "idle"),
    [
        ([[0, 1, 2, 3], [4, 5, 6, 7]], 2, {0: [0, 1], 2: [2, 3], 4: [4, 5], 6: [6, 7]}, []),
        ([[0, 1, 2, 3], [4, 5, 6, 7]], 3, {0: [0, 1, 2], 4: [4, 5, 6]}, [3, 7]),
        ([[0, 1, 2, 3, 4, 5], [6, 7]], 2, {0: [0, 1], 2: [2, 3], 4: [4, 5], 6: [6, 7]}, []),
        ([[0, 1, 2, 3, 4, 5], [6, 7]], 4, {0: [0, 1, 2, 3]}, [4, 5, 6, 7]),
        ([[0, 2, 4], [1, 3, 5]], 2, {0: [0, 2], 1: [1, 3]}, [4, 5]),  # ranks placed round-robin by node
        ([[0, 1, 2]], 1, {0: [0], 1: [1], 2: [2]}, []),
    ],
    ids=["2x4 by 2", "2x4 by 3", "uneven 6+2 by 2", "uneven 6+2 by 4", "round-robin", "one node by 1"],
)
def test_groups_stay_inside_a_node_and_leftover_ranks_sit_out(nodes, per_case, leaders, idle):
    plan = plan_groups(nodes, per_case)
    assert sorted(plan) == sorted(r for node in nodes for r in node)  # every rank has a role
    assert {r: g for r, (lead, g) in plan.items() if lead} == leaders
    assert sorted(r for r, (_, g) in plan.items() if not g) == idle
    for rank, (lead, group) in plan.items():
        if group:
            assert rank in group and lead == (rank == group[0])
            assert any(set(group) <= set(node) for node in nodes)  # one node per group
            assert plan[group[0]] == (True, group)  # the leader's group is the member's group


def test_a_case_larger_than_every_node_is_refused():
    with pytest.raises(ValueError, match=r"ranks_per_case = 5 is larger than the job's ranks on one node \(4\)"):
        plan_groups([[0, 1, 2, 3], [4, 5, 6, 7]], 5)


class FakeChannel:
    """Leaders' requests queued by the test, answers recorded."""

    def __init__(self):
        self.pending = deque()
        self.answers = []

    def requests(self):
        while self.pending:
            yield self.pending.popleft()

    def assign(self, leader, index):
        self.answers.append((leader, index))


def test_dispatch_to_the_leaders_of_two_nodes_hands_out_every_case_once_longest_first(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(
        f'[campaign]\nbase_scene = "{TINY}"\noutput = "out"\nranks_per_case = 2\n'
        '[sweep]\n"numerics.duration" = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]\n'
    )
    campaign = load_campaign(path)
    campaign.output.mkdir()
    channel = FakeChannel()
    plan = plan_groups([[0, 1, 2, 3], [4, 5, 6, 7]], 2)
    others = [r for r, (lead, _) in plan.items() if lead and r != 0]
    dispatcher = Dispatcher(campaign, channel, deque(range(len(campaign.cases))), skipped=0)
    handed = [dispatcher.next_case()]  # rank 0 takes its own first case
    for leader in others:
        channel.pending.append((leader, {"outcome": None}))
    while dispatcher.stopped < len(others):
        dispatcher.serve()
        for leader, index in channel.answers:
            if index is not None:
                handed.append(index)
                outcome = Outcome(campaign.cases[index].case_id, "success", "", {"total_s": 1.0}, "test")
                channel.pending.append((leader, {"outcome": outcome.to_dict()}))
        channel.answers.clear()
    assert sorted(handed) == list(range(len(campaign.cases)))  # every case once
    costs = [campaign.cases[i].estimated_cost() for i in handed]
    assert costs == sorted(costs, reverse=True)  # longest first
    assert sorted(dispatcher.outcomes) == sorted(handed[1:])  # every leader's outcome gathered
    assert dispatcher.running == {}


def test_the_child_mpirun_of_a_case_stays_on_its_leaders_host():
    cmd = command(2)
    assert cmd[:5] == ["mpirun", "-np", "2", "--host", f"{socket.gethostname()}:2"]
    assert "mpirun" not in command(1) and command(1)[2] == "liggghts"
