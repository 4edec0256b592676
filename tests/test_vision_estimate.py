"""Stick-figure estimation against known 3-D arm poses: the perspective method (ours) and the
thesis's orthographic one, registration, the depth ambiguity, statuses and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from blob_oracle import blobs

from robotlib.common.errors import BadInput
from robotlib.pipeline.marker_step import MarkerRules, markers
from vision import (
    Camera,
    Marker,
    Markers,
    OrthographicEstimator,
    PerspectiveEstimator,
    StickFigureEstimator,
    YUV422Frame,
)
from vision.markers import marker_colour_index
from vision.stick_figure import stick_error_deg
from vision.study_plots import plot_direction_errors
from vision.table_training import train_colour_table

try:
    from test_vision_scene import MARKER_RADIUS_M, NAO_CAMERA, arm_points, render, training_set
except ImportError:  # tests/ imported as a package
    from tests.test_vision_scene import (
        MARKER_RADIUS_M,
        NAO_CAMERA,
        arm_points,
        render,
        training_set,
    )

def estimator(method: str, camera: Camera | None = None) -> StickFigureEstimator:
    return PerspectiveEstimator(camera) if method == "perspective" else OrthographicEstimator()


def markers_from_classes(classes: np.ndarray, index: dict, min_area_px: int) -> Markers:
    return markers(blobs(classes, sorted(index.values()), min_area_px), index,
                   MarkerRules(min_area_px=min_area_px))


REGISTRATION = [np.radians([-5 + 0.2 * k, 0, -5 + 0.2 * k, 0]) for k in range(10)]


def circle_trajectory(n: int = 60) -> np.ndarray:
    """Drawing a circle: q1 in 5..55 deg, and the forearm swinging towards the camera (q2 < 0)."""
    t = np.linspace(0, 2 * np.pi, n)
    r1 = -20 + 25 * np.sin(t)
    q1 = 30 + 25 * np.cos(t)
    r2 = r1 + 20 + 15 * np.sin(2 * t)
    q2 = 20 + 40 * np.cos(t)
    return np.radians(np.stack([r1, q1, r2, q2], axis=1))


def exact_markers(stick: np.ndarray, camera: Camera = NAO_CAMERA, shoulder=None) -> Markers:
    pts = arm_points(stick) if shoulder is None else arm_points(stick, shoulder)
    uv, depth = camera.project(pts)
    radius = camera.fx_px * MARKER_RADIUS_M / depth
    ms = [Marker((float(u), float(v)), float(np.pi * r**2))
          for (u, v), r in zip(uv, radius, strict=True)]
    return Markers(*ms, ("ok", "ok", "ok"))


def run(est: StickFigureEstimator, markers: list[Markers], truth: np.ndarray):
    errs, statuses, sticks = [], [], []
    for m, s in zip(markers, truth, strict=True):
        fig, status = est.estimate(m)
        statuses.append(status)
        sticks.append(fig.as_array())
        errs.append(stick_error_deg(fig.as_array(), s))
    return np.array(errs), statuses, np.array(sticks)


@pytest.mark.parametrize(
    "camera",
    [NAO_CAMERA,
     Camera.looking_forward(320, 240, 47.8, 36.8, position_m=(0.0, 0.05, 0.4), pitch_down_deg=12)],
)
def test_perspective_is_exact_on_exact_marker_centres(camera: Camera) -> None:
    est = PerspectiveEstimator(camera)
    est.register([exact_markers(s, camera) for s in REGISTRATION])
    truth = circle_trajectory()
    errs, statuses, _ = run(est, [exact_markers(s, camera) for s in truth], truth)
    assert errs.max() < 1e-6  # degrees
    assert set(statuses) == {"ok"}


def test_thesis_method_is_right_only_where_its_assumptions_hold() -> None:
    truth = circle_trajectory()
    away = truth.copy()
    away[:, 3] = np.abs(away[:, 3])  # q >= 0 for both segments, the thesis's assumption
    # nearly orthographic: a telephoto camera 40 m away
    far = Camera.looking_forward(320, 240, 2.0, 1.5, position_m=(1.7 - 40.0, -0.5, 0.0))
    est = OrthographicEstimator().register([exact_markers(s, far) for s in REGISTRATION])
    errs, _, _ = run(est, [exact_markers(s, far) for s in away], away)
    # near q = 0 arccos amplifies the 0.75 % depth spread of the arm into a few degrees
    assert errs.mean() < 0.5
    # the Nao's camera 1.7 m away: perspective breaks "L / Lmax = cos q"
    est = OrthographicEstimator().register([exact_markers(s) for s in REGISTRATION])
    errs, statuses, sticks = run(est, [exact_markers(s) for s in truth], truth)
    assert errs.mean() > 3.0
    assert np.all(sticks[:, [1, 3]] >= 0)  # q >= 0 always: it cannot see the arm come closer
    assert "clipped" in statuses


@pytest.fixture(scope="module")
def rendered():
    train = training_set(seed=11, n=6)
    table = train_colour_table([s.frame for s in train], [s.mask for s in train], seed=0,
                              sigmas=(2.0, 4.0, 8.0, 16.0), cap_per_class=800)
    index = marker_colour_index(table.class_names)
    rng = np.random.default_rng(0)

    def markers(stick, noise):
        sc = render(arm_points(stick), rng, sigma_y=noise, sigma_uv=noise)
        return markers_from_classes(table.classify(sc.frame), index, min_area_px=10)

    truth = circle_trajectory()
    data = {noise: ([markers(s, noise) for s in REGISTRATION], [markers(s, noise) for s in truth])
            for noise in (0.0, 3.0)}
    return data, truth, table


def test_frames_without_usable_markers_give_no_figure(rendered) -> None:
    data, _, table = rendered
    index = marker_colour_index(table.class_names)
    est = PerspectiveEstimator(NAO_CAMERA).register(data[0.0][0])
    black = YUV422Frame(np.tile(np.array([0, 128], np.uint8), (240, 320, 1)))
    m = markers_from_classes(table.classify(black), index, min_area_px=10)
    assert est.estimate(m) == (None, "missing")
    assert m.describe() == "missing: shoulder missing, elbow missing, wrist missing"
    # a second green disc of the same size: which one is the shoulder is not known
    rng = np.random.default_rng(4)
    pts = arm_points(np.radians([0, 10, 20, 10]))
    decoy = pts + [0.0, 0.4, 0.0]  # a second shoulder-like marker 0.4 m to the robot's left
    sc = render(pts, rng)
    other = render(decoy, rng, draw=(True, False, False))
    data2 = sc.frame.data.copy()
    green = other.mask == 1
    data2[green] = other.frame.data[green]
    m = markers_from_classes(table.classify(YUV422Frame(data2)), index, min_area_px=10)
    assert m.joint_status[0] == "ambiguous"
    assert est.estimate(m) == (None, "ambiguous")


@pytest.mark.parametrize("noise", [0.0, 3.0])
def test_perspective_beats_the_thesis_on_rendered_frames(rendered, noise: float) -> None:
    data, truth, _ = rendered
    reg, frames = data[noise]
    assert all(m.status == "ok" for m in reg + frames)
    persp = PerspectiveEstimator(NAO_CAMERA).register(reg)
    errs_p, statuses, sticks = run(persp, frames, truth)
    thesis = OrthographicEstimator().register(reg)
    errs_t, _, _ = run(thesis, frames, truth)
    # measured (seed 0): perspective 0.3/0.9 deg mean upper/lower, thesis 8.5/16 deg
    assert errs_p.mean(axis=0).max() < 1.5
    assert np.percentile(errs_p, 95) < 4.0
    assert errs_t.mean() > 3 * errs_p.mean()
    # the forearm swings towards the camera (true q2 < -10 deg): the right depth root is chosen
    towards = truth[:, 3] < np.radians(-10)
    assert towards.sum() >= 5 and np.all(sticks[towards, 3] < 0)
    assert set(statuses) <= {"ok", "ray_missed"}


def test_the_area_cue_keeps_the_forearm_on_the_right_depth_branch(rendered) -> None:
    # the forearm's true path touches the point where both depth roots meet (q2 near -20 deg);
    # with continuity alone the tracker may leave on the mirrored branch and stay there
    data, truth, _ = rendered
    reg, frames = data[3.0]
    with_area = run(PerspectiveEstimator(NAO_CAMERA).register(reg), frames, truth)
    without = run(PerspectiveEstimator(NAO_CAMERA, area_weight=0.0).register(reg),
                  frames, truth)
    # measured (seed 0): lower-arm mean 0.7 deg with the cue, 37 deg without
    assert with_area[0][:, 1].mean() < 1.5
    assert without[0][:, 1].mean() > 5 * with_area[0][:, 1].mean()


def test_error_plot_is_written(tmp_path, rendered) -> None:
    data, truth, _ = rendered
    reg, frames = data[3.0]
    errs = {m: run(estimator(m, NAO_CAMERA).register(reg), frames, truth)[0]
            for m in ("perspective", "thesis")}
    plot_direction_errors(errs, str(tmp_path / "errors.png"))
    assert (tmp_path / "errors.png").stat().st_size > 1000


def test_a_ray_that_misses_gives_the_closest_point_and_a_flag() -> None:
    est = PerspectiveEstimator(NAO_CAMERA)
    est.register([exact_markers(s) for s in REGISTRATION])
    m = exact_markers(np.zeros(4))
    s = m.shoulder.centre_px
    far_elbow = Marker((s[0] + 1.3 * (m.elbow.centre_px[0] - s[0]), m.elbow.centre_px[1]), 180.0)
    fig, status = est.estimate(Markers(m.shoulder, far_elbow, m.wrist, m.joint_status))
    assert "ray_missed" in status.split("+")
    upper = fig.directions()[0]
    ray = NAO_CAMERA.ray(far_elbow.centre_px)
    assert abs(upper @ ray) < 1e-9  # perpendicular to the line of sight


def test_missing_and_ambiguous_markers() -> None:
    reg = [exact_markers(s) for s in REGISTRATION]
    m = exact_markers(np.radians([10, 20, 30, 20]))
    for method in ("perspective", "thesis"):
        est = estimator(method, NAO_CAMERA).register(reg)
        fig, status = est.estimate(Markers(m.shoulder, None, m.wrist, ("ok", "missing", "ok")))
        assert fig is None and status == "missing"
        fig, status = est.estimate(Markers(m.shoulder, m.elbow, None, ("ok", "ok", "ambiguous")))
        assert fig is None and status == "ambiguous"
        fig, status = est.estimate(Markers(m.shoulder, m.elbow, m.wrist, m.joint_status,
                                           touching=("shoulder", "elbow")))
        assert fig is not None and "touching" in status.split("+")


def test_registration_and_construction_errors_are_bad_input() -> None:
    reg = [exact_markers(s) for s in REGISTRATION]
    with pytest.raises(BadInput, match="not registered"):
        PerspectiveEstimator(NAO_CAMERA).estimate(reg[0])
    with pytest.raises(BadInput, match="needs 10 frames, got 9"):
        OrthographicEstimator().register(reg[:9])
    broken = reg[:4] + [Markers(reg[4].shoulder, None, reg[4].wrist, ("ok", "missing", "ok"))]
    with pytest.raises(BadInput, match="frame 4 lacks a marker"):
        OrthographicEstimator().register(broken + reg[5:])
    with pytest.raises(BadInput, match="needs a Camera"):
        PerspectiveEstimator(None)  # type: ignore[arg-type]
    est = OrthographicEstimator().register(reg)
    nan = Marker((float("nan"), 1.0), 10.0)
    with pytest.raises(BadInput, match="finite"):
        est.estimate(Markers(nan, reg[0].elbow, reg[0].wrist, ("ok",) * 3))


def test_the_branch_filter_follows_the_area_and_accumulates() -> None:
    """`branch_step`: a blob the size the near root predicts moves belief to the near root, more
    with every frame; with the roots far apart the belief does not leak to the other branch."""
    from vision.depth_branch import branch_step

    near = np.array([0.6, -0.8, 0.0])
    far = np.array([-0.6, -0.8, 0.0])  # 73.7 deg apart: no switching between them
    predicted = np.array([0.0, -1.0, 0.0])  # as close to one as to the other
    t_near, t_far, reg_area, reg_range, sd = 0.9, 1.1, 100.0, 1.0, 0.5
    area_near = reg_area * (reg_range / t_near) ** 2  # what the near root predicts
    args = (t_near, t_far, area_near, reg_area, reg_range, sd, predicted, 10.0, 1.0, 10.0)
    p1 = branch_step(0.5, 0.5, near, far, *args)
    p2 = branch_step(*p1, near, far, *args)
    assert 0.5 < p1[0] < p2[0] < 1.0 and abs(sum(p2) - 1.0) < 1e-12
    no_area = (t_near, t_far, area_near, reg_area, reg_range, sd, predicted, 10.0, 0.0, 10.0)
    assert branch_step(0.3, 0.7, near, far, *no_area) == pytest.approx((0.3, 0.7), abs=1e-3)


def test_the_upper_arm_is_known_without_the_wrist() -> None:
    """With the wrist hidden, the shoulder and elbow still give the upper arm: one of the two
    depth branches is the true direction; the thesis method cannot tell."""
    from dataclasses import replace

    from vision.stick_figure import rq_to_direction

    est = PerspectiveEstimator(NAO_CAMERA)
    est.register([exact_markers(s, NAO_CAMERA) for s in REGISTRATION])
    before = est._state.copy()
    for s in circle_trajectory(12):
        hidden = replace(exact_markers(s, NAO_CAMERA), wrist=None, joint_status=("ok", "ok",
                                                                                  "missing"))
        options = est.upper_directions(hidden)
        assert 1 <= len(options) <= 2
        np.testing.assert_allclose(np.linalg.norm(options, axis=1), 1.0)
        true_upper = rq_to_direction(s[:2])
        assert np.degrees(np.arccos(np.clip(options @ true_upper, -1, 1))).min() < 1e-5
    np.testing.assert_array_equal(est._state, before)  # the filter is not touched
    no_elbow = replace(exact_markers(REGISTRATION[0]), elbow=None)
    assert est.upper_directions(no_elbow).shape == (0, 3)
    thesis = OrthographicEstimator()
    thesis.register([exact_markers(s) for s in REGISTRATION])
    assert thesis.upper_directions(exact_markers(REGISTRATION[0])).shape == (0, 3)


def test_the_wrist_ray_is_known_without_the_elbow() -> None:
    """With the elbow hidden, the perspective method still places the shoulder and the wrist
    marker's ray: the true wrist is on it, at the true hand's distance from the shoulder (in
    registration units, scaled by the registered arm); the thesis method cannot tell."""
    from dataclasses import replace

    from vision.stick_figure import rq_to_direction

    est = PerspectiveEstimator(NAO_CAMERA)
    est.register([exact_markers(s, NAO_CAMERA) for s in REGISTRATION])
    before = est._state.copy()
    for s in circle_trajectory(12):
        hidden = replace(exact_markers(s, NAO_CAMERA), elbow=None,
                         joint_status=("ok", "missing", "ok"))
        ray = est.wrist_ray(hidden)
        assert ray is not None and ray.lengths == est.registration_.length
        l1, l2 = ray.lengths
        hand = l1 * rq_to_direction(s[:2]) + l2 * rq_to_direction(s[2:])
        to_hand = ray.shoulder + hand - ray.origin
        assert np.linalg.norm(np.cross(to_hand, ray.direction)) < 1e-6 * np.linalg.norm(to_hand)
        assert to_hand @ ray.direction > 0
    np.testing.assert_array_equal(est._state, before)  # the filter is not touched
    no_wrist = replace(exact_markers(REGISTRATION[0]), wrist=None)
    assert est.wrist_ray(no_wrist) is None
    thesis = OrthographicEstimator()
    thesis.register([exact_markers(s) for s in REGISTRATION])
    assert thesis.wrist_ray(exact_markers(REGISTRATION[0])) is None


def test_strong_area_evidence_moves_the_filter_off_a_branch_its_prediction_favours() -> None:
    """A forearm the filter holds on the wrong root after the roots met (a3_s1_t1 at rest, in
    the world frame): the roots are 43 deg apart, the prediction from the filter's own track
    lies on the wrong one, and the blob's area favours the other by 13 nats. The default model
    moves there in one frame; a motion scale of 10 deg held the wrong root (9 nats against
    it)."""
    from vision.depth_branch import BranchModel, branch_step

    near = np.array([0.0, -1.0, 0.0])
    far = np.array([np.sin(np.radians(43.0)), -np.cos(np.radians(43.0)), 0.0])
    t_far, reg_area, reg_range, sd = 2.1, 250.0, 2.0, 0.03
    area = reg_area * (reg_range / t_far) ** 2  # the blob the far root predicts
    # the near root, nearer the camera, predicts a blob larger by 13 nats' worth of ln(area)
    t_near = reg_range / np.exp(0.5 * (np.log(area / reg_area) + np.sqrt(2.0 * 13.0) * sd))
    assert t_near < t_far
    belief = (1.0 - 1e-3, 1e-3)  # confidently on the near root
    m = BranchModel()
    near_p, far_p = branch_step(*belief, near, far, t_near, t_far, area, reg_area, reg_range,
                                sd, near, m.switch_scale_deg, m.area_weight, m.motion_scale_deg)
    assert far_p > 0.9
    held = branch_step(*belief, near, far, t_near, t_far, area, reg_area, reg_range, sd, near,
                       m.switch_scale_deg, m.area_weight, 10.0)
    assert held[0] > 0.9  # the old motion scale keeps the wrong root
    no_area = branch_step(*belief, near, far, t_near, t_far, area, reg_area, reg_range, sd,
                          near, m.switch_scale_deg, 0.0, m.motion_scale_deg)
    assert no_area[0] > 0.99  # without the area cue continuity keeps the branch
