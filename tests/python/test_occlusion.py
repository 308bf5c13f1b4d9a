"""Occlusions on real footage (tests/python/occlusion.py builds the references without relalt's
tracker): a point hidden by a passer-by is found again when it reappears, and is never reported
measured on the occluder."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

import relalt

import occlusion as oc  # tests/python (pytest pythonpath)
import realdata as rd
import squares_render as sr


@pytest.fixture(scope="module")
def vtest_frames():
    return oc.vtest_frames()


@pytest.fixture(scope="module")
def vtest(vtest_frames):
    return vtest_frames, oc.visible(vtest_frames, oc.VTEST_CONES)


def test_vtest_reference(vtest):
    """The reference itself: both cones are hidden now and then (the footage tests something),
    visible in ~91 % of the frames, and where visible their patch is where it was in frame 0."""
    frames, vis = vtest
    assert 0.89 < vis.mean() < 0.93
    assert np.all(vis[0]) and np.all((~vis).sum(axis=0) > 40)


def test_vtest_cones_behind_pedestrians(vtest):
    frames, vis = vtest
    r = oc.fixed_camera_figures(oc.relalt_track(frames, oc.VTEST_CONES), oc.VTEST_CONES, vis)
    lk = oc.fixed_camera_figures(oc.lk_track(frames, oc.VTEST_CONES), oc.VTEST_CONES, vis)
    print(f"relalt {r}\nLK {lk}")
    assert r["elsewhere"] == 0, r  # never measured on a pedestrian
    assert r["right"] >= 0.88, r
    assert r["right"] >= lk["right"] + 0.3, (r, lk)


#: Other clicks on the same footage (bench/occlusion_clicks.py runs more): the first and second
#: cone each with the third, which a passer-by arriving in front of it once pushed 4 px off (NCC
#: 0.80, the key alignment failing); and two static corners that cv2.goodFeaturesToTrack finds in
#: frame 0, beside a white post's foot and on a building, where the first once sat 3 px off, on
#: the post, for ten frames while a head passed below (NCC 0.75, the key alignment failing); and
#: the fourth cone with the first and with the third: half covered by a passer-by, it was measured
#: on its visible half, 2.3–2.7 px off, for 3 and 5 frames, aligned to its key blurred as no
#: motion had blurred the frame (the partner's window was not smeared); and the rear corner of
#: a parked car with a corner of the building behind it, which slid along the car's edge with a
#: passer-by's, up to 19 px, as he walked in front of it (frames 731-741, NCC 0.87-0.93); and the
#: tip of a white paper on the ground with a corner of a bench, which a dark coat covers in
#: frames 630-661: its edge against the paper made a tip that moved with it, followed up to 13 px
#: (frames 633-649, NCC 0.87-1.0).
OTHER_CLICKS = {
    "cones-1-3": oc.VTEST_ALL_CONES[[0, 2]],
    "cones-2-3": oc.VTEST_ALL_CONES[[1, 2]],
    "cones-1-4": oc.VTEST_ALL_CONES[[0, 3]],
    "cones-3-4": oc.VTEST_ALL_CONES[[2, 3]],
    "post-window": np.array([[552.0, 112.0], [438.0, 31.0]]),
    "car-rear": np.array([[736.0, 79.0], [676.0, 57.0]]),
    "paper-tip": np.array([[350.0, 461.0], [23.0, 442.0]]),
}


@pytest.mark.parametrize("name", list(OTHER_CLICKS))
def test_vtest_other_clicks_never_measured_off_the_point(vtest_frames, name):
    """Where the key alignment did not confirm the position, the template must match as on a
    confident frame, and a smear must be both points': a point an arriving occluder (or LK)
    pushed off is lost, not measured."""
    clicks = OTHER_CLICKS[name]
    vis = oc.visible(vtest_frames, clicks)
    r = oc.fixed_camera_figures(oc.relalt_track(vtest_frames, clicks), clicks, vis)
    print(f"relalt {r}")
    assert r["elsewhere"] == 0, r
    assert r["right"] >= 0.9, r


def _lost_and_found(frames, clicks, watch_from: int, until: int):
    """Tracks clicks through frames[:until]; point 0 must never be measured more than 2 px from
    its click from frame watch_from on. Returns every frame where it was lost with cause slid,
    and the first frame after the first of them from watch_from on where it was measured again
    (None if never)."""
    t = relalt.Tracker()
    assert t.init(frames[0], clicks).status == relalt.TrackStatus.ok
    slid, back = [], None
    for k in range(1, until):
        r = t.update(frames[k])
        s, p = r.states[0], np.asarray(r.points)[0]
        if r.causes[0] == relalt.LossCause.slid:
            slid.append(k)
        if k >= watch_from and s != relalt.PointState.lost:
            assert np.linalg.norm(p - clicks[0]) <= 2.0, (k, p)
            if back is None and any(j >= watch_from for j in slid):
                back = k
    return slid, back


@pytest.mark.parametrize("partner", [(676.0, 57.0), (424.0, 178.0)])
def test_vtest_corner_that_slid_with_a_passer_by_is_lost_then_found(vtest_frames, partner):
    """The car's rear corner, as the passer-by's edge crosses it: lost (slid) as soon as it moved
    against its partner where its surroundings did not, not re-acquired along the slide, and
    found again on the corner after. The second partner is itself lost and re-acquired in every
    frame there (the corner's prediction then takes its own motion)."""
    clicks = np.array([OTHER_CLICKS["car-rear"][0], partner])
    slid, back = _lost_and_found(vtest_frames, clicks, 725, 760)
    assert slid and 728 <= slid[0] <= 736, slid
    assert back is not None and back <= 750, back


@pytest.mark.parametrize("partner", [(23.0, 442.0), (423.0, 147.0)])
def test_vtest_tip_a_coat_covers_is_lost_not_followed_along_its_edge(vtest_frames, partner):
    """The paper's tip, as a dark coat walks over it: the coat's edge against the paper is a tip
    of the same shape that moves with the coat, and the surroundings, half covered by it, match
    as badly at the point as where the partner puts it. Its window darkening by a third as the
    partner's does not, it is lost (slid) as soon as it moved, neither measured nor re-acquired
    on the coat's edge, and found again on the paper when the coat has passed."""
    clicks = np.array([OTHER_CLICKS["paper-tip"][0], partner])
    slid, back = _lost_and_found(vtest_frames, clicks, 625, 680)
    slid = [k for k in slid if k >= 625]
    assert slid and 631 <= slid[0] <= 636, slid
    assert back is not None and back <= 670, back


def test_tree_through_a_window_never_measured_off_the_point():
    """Other footage: opencv-doc's tree.avi (fixed camera, leaves moving in the wind, the light
    changing, a hand in front of the right half at the end). Eight random pairs of its static
    corners: relalt never measures a point more than 2 px from its click, and is right at least
    as often as plain LK, which does measure points off them there."""
    frames = oc.tree_frames()
    static, _ = oc.static_corners(frames, 20)
    rng = np.random.default_rng(1)
    off, right, lk_off, lk_right = 0, [], 0, []
    for _ in range(8):
        clicks = static[rng.choice(len(static), 2, replace=False)]
        vis = oc.visible(frames, clicks)
        r = oc.fixed_camera_figures(oc.relalt_track(frames, clicks), clicks, vis)
        lk = oc.fixed_camera_figures(oc.lk_track(frames, clicks), clicks, vis)
        off, lk_off = off + r["elsewhere"], lk_off + lk["elsewhere"]
        right.append(r["right"]), lk_right.append(lk["right"])
    print(f"relalt right {np.mean(right):.3f}, off {off} | LK right {np.mean(lk_right):.3f}, off {lk_off}")
    assert len(static) >= 8 and lk_off > 0
    assert off == 0
    assert np.mean(right) >= np.mean(lk_right)


def test_exposure_change_is_not_an_occluder():
    """An occluder changes one point's level, a change of exposure both points': on a render of
    the paper (aero1.jpg) seen while descending 5 cm a frame, so that the two points move apart
    by 1.4-3.7 px a frame (more than the rule's step), the exposure drops by 40 % at frame 7.
    Both points stay tracked on their corners, though one of them is re-keyed in the dark frame
    and the other not (their keys' levels then differ by the drop)."""
    rng = np.random.default_rng(3)
    euler = np.array([0.02, -0.03, 0.4])
    frames, truth = [], []
    for k in range(14):
        cam = np.array([0.0, 0.0, -(1.6 - 0.05 * k)])
        frames.append(sr.shot(euler, cam, rng, 1.0 if k < 7 else 0.6, False))
        truth.append(rd.project(sr.K, rd.camera_from_euler(euler), cam, sr.CORNERS_NED)[list(sr.TARGET)])
    t = relalt.Tracker()
    assert t.init(frames[0], truth[0]).status == relalt.TrackStatus.ok
    for k in range(1, len(frames)):
        r = t.update(frames[k])
        assert all(s != relalt.PointState.lost for s in r.states), (k, r.causes)
        assert np.all(np.linalg.norm(np.asarray(r.points) - truth[k], axis=1) < 0.5), k


#: ViSP mbt/cube, the top face's edge 5–6 clicked at frame 0's corners (realdata.mbt_frame0):
#: read off the frames by hand, corner 5 (the top face's left corner, a silhouette corner) is
#: clear of the cylinder until frame 185 and has the cylinder's outline on it from frame 194 to
#: the last (217); corner 6 is never hidden.
MBT_CLEAR_UNTIL, MBT_HIDDEN_FROM = 185, 194


def test_mbt_cube_corner_behind_the_cylinder():
    folder = rd.data_path(rd.VISP, "mbt/cube", rd.VISP_PACKAGE)
    frames = [rd.read_grey(os.path.join(folder, n)) for n in sorted(os.listdir(folder)) if n.endswith(".pgm")]
    clicks = rd.mbt_frame0().image_corners[[5, 6]]
    t = relalt.Tracker()
    assert t.init(frames[0], clicks).status == relalt.TrackStatus.ok
    states = np.array([t.update(f).states for f in frames[1:]]).astype(int)  # row k-1 = frame k
    lost = states == int(relalt.PointState.lost)
    assert not lost[:MBT_CLEAR_UNTIL - 1].any()  # both measured while clear
    assert not lost[:, 1].any()
    assert lost[MBT_HIDDEN_FROM - 1:, 0].all()  # never on the cylinder's outline
    # Plain LK follows corner 5 onto the cylinder's outline and says it tracks it there.
    p = np.asarray(clicks, np.float32).reshape(-1, 1, 2)
    lk_ok = []
    for k in range(1, len(frames)):
        p, st, _ = cv2.calcOpticalFlowPyrLK(frames[k - 1], frames[k], p, None, winSize=(21, 21), maxLevel=3)
        lk_ok.append(bool(st[0, 0]))
    assert all(lk_ok[MBT_HIDDEN_FROM - 1:])


def test_a_tracker_started_again_is_a_new_one(vtest_frames):
    """init() again, after a track that held positions and lost a point (slid), tracks exactly
    as a new tracker does, on the same clicks and on others: nothing of the old track's is
    compared with the new one."""

    def run(t, clicks, start):
        assert t.init(vtest_frames[start], clicks).status == relalt.TrackStatus.ok
        out = []
        for f in vtest_frames[start + 1:start + 40]:
            r = t.update(f)
            out.append((np.asarray(r.points).tobytes(), tuple(r.states), tuple(r.causes)))
        return out

    car, cones = OTHER_CLICKS["car-rear"], OTHER_CLICKS["cones-1-3"]
    used = relalt.Tracker()
    first = run(used, car, 715)
    assert run(used, cones, 0) == run(relalt.Tracker(), cones, 0)
    assert run(used, car, 715) == first
