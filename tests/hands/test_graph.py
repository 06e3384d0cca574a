import numpy as np

from lerobot_get.hands import get_hand
from lerobot_get.hands.graph import embodiment_graph, joint_features


def _at(hand, matrix, a, b):
    return matrix[hand.index(a), hand.index(b)]


def test_full_hand_distances():
    hand = get_hand("001")
    g = embodiment_graph(hand)
    assert (g.spd == g.spd.T).all() and (np.diag(g.spd) == 0).all()
    for a in ("1", "5", "9", "12"):  # palm-mounted joints form a clique
        for b in ("1", "5", "9", "12"):
            assert _at(hand, g.spd, a, b) == (0 if a == b else 1)
    assert _at(hand, g.spd, "3", "11") == 7  # index DIP to ring DIP: 3 up, 1 across, 3 down
    assert _at(hand, g.spd, "1", "0") == 1 and _at(hand, g.spd, "0", "2") == 1


def test_parent_and_child_distances_follow_the_chain():
    hand = get_hand("142")  # index 1-0-2-3, thumb 12-13-15, ring 9
    g = embodiment_graph(hand)
    assert _at(hand, g.parent_distance, "1", "3") == 3  # 1 is 3 joints above 3
    assert _at(hand, g.parent_distance, "12", "15") == 2
    assert _at(hand, g.parent_distance, "3", "1") == 0  # not an ancestor
    assert _at(hand, g.parent_distance, "1", "12") == 0  # other finger
    assert (g.child_distance == g.parent_distance.T).all()
    assert (g.parent_distance[hand.index("9")] == 0).all()  # a one-joint finger has no descendants
    assert g.spd.shape == (8, 8)


def test_joint_features_are_origins_relative_to_parent_link():
    hand = get_hand("605")
    feats = joint_features(hand)
    assert feats.shape == (15, 6)
    np.testing.assert_allclose(feats[hand.index("0"), :3], [-0.0122, 0.0531, 0.0145], atol=1e-6)
