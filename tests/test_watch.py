"""The watch (steps 1-5 of the main job, robotlib/pipeline/watch.py): when frames are rendered
and when they are perceived."""

from __future__ import annotations

from robotlib.pipeline.config import ImitationConfig


def test_watch_renders_every_frame_before_perceiving_any(monkeypatch) -> None:
    """The camera's frames are rendered first and then perceived back to back, as from a
    camera's buffer (`watch`): no rendering between two perceived frames, where it would leave
    the perceiving core's caches cold; the progress follows the rendering."""
    import robotlib.pipeline.watch as watching
    from robotlib.pipeline.stick_figure_step import VisionSource

    events: list[tuple[str, int]] = []
    observe = watching.observe

    def rendering(*args, **kwargs):
        for obs in observe(*args, **kwargs):
            events.append(("render", obs.index))
            yield obs

    markers = VisionSource.markers

    def perceiving(self, obs):
        events.append(("perceive", obs.index))
        return markers(self, obs)

    monkeypatch.setattr(watching, "observe", rendering)
    monkeypatch.setattr(VisionSource, "markers", perceiving)
    watched = watching.watch(ImitationConfig(figure="vline", noise_sigma=0.0),
                             progress=lambda done, total: events.append(("progress", done)))
    n = watched.demo.n_frames
    assert events[:2 * n] == [e for i in range(n) for e in (("render", i), ("progress", i + 1))]
    assert events[2 * n:] == [("perceive", i) for i in range(n)]
    assert len(watched.perception.frames) == n
