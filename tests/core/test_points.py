from facedrive_addon.core import points as P


def test_fifteen_points_in_spec_order():
    assert P.POINT_IDS == tuple(f"P{i}" for i in range(1, 15)) + ("N",)
    assert P.N_POINTS == 15 and P.NOSE == 14
    assert [p.index for p in P.POINTS] == list(range(15))


def test_left_right_pairs_mirror_each_other():
    perm = P.mirror_permutation()
    assert sorted(perm) == list(range(15))
    assert all(perm[perm[i]] == i for i in range(15))
    for p in P.POINTS:
        partner = P.POINTS[perm[p.index]]
        assert {p.side, partner.side} in ({"L", "R"}, {"C"})


def test_track_names_round_trip():
    for p in P.POINTS:
        assert P.parse_track_name(P.track_name(p)) == p.id
        assert P.parse_track_name(p.id) == p.id
    assert P.track_name("P1") == "P1 upper lip"
    assert P.parse_track_name("p3 my note") == "P3"
    assert P.parse_track_name("P1.001") is None        # a Blender duplicate is not the point
    assert P.parse_track_name("Track") is None
    assert P.parse_track_name("P15") is None


def test_mirrored_video_switch():
    assert P.subject_left_is_image_right(False) is True
    assert P.subject_left_is_image_right(True) is False


def test_one_mirror_rule_for_points_and_landmarks():
    from facedrive_addon.core import points as P
    from facedrive_addon.core.landmarks import LANDMARK_IDS
    from facedrive_addon.core.rigdef import mirror_id as rig_mirror

    assert rig_mirror is P.mirror_id
    for lid in LANDMARK_IDS:
        assert P.mirror_id(P.mirror_id(lid)) == lid
    assert [P.mirror_id(p.id) for p in P.POINTS] == [P.POINTS[i].id for i in P.mirror_permutation()]
    assert (P.mirror_id("EYE_L"), P.mirror_id("JAW"), P.mirror_id("N")) == ("EYE_R", "JAW", "N")
