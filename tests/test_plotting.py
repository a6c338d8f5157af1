"""course.plots.plotting: moving the artists of a 3D chain through matplotlib's public API."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from course import Chain, Joint  # noqa: E402
from course.plots.plotting import draw_chain, draw_target, update_chain, update_target  # noqa: E402


def test_a_3d_chain_and_target_move_to_their_new_places():
    arm = Chain([Joint.revolute(1.0, axis=(0, 0, 1)), Joint.revolute(1.0, axis=(0, 1, 0))], dim=3)
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    artists = draw_chain(ax, arm, [0.0, 0.0])
    target = draw_target(ax, [0.0, 0.0, 0.0])
    update_chain(artists, arm, [0.3, 0.5])
    update_target(target, [1.0, 2.0, 3.0])
    fig.canvas.draw()
    # mplot3d keeps a scatter's 3D points in _offsets3d: read here only to check the public setters
    assert np.allclose(np.array(artists["joints"]._offsets3d).T, arm.joint_positions([0.3, 0.5]))
    assert np.allclose(np.ravel(target._offsets3d), [1.0, 2.0, 3.0])
    plt.close(fig)


# -- the arguments are checked before anything is drawn (issue 27) ---------------------------------------------
import pytest  # noqa: E402

from course import planar_chain, solve  # noqa: E402
from course.plots.plotting import (  # noqa: E402
    MAX_SAMPLES,
    animate,
    draw_frames,
    draw_limits,
    draw_manipulability,
    draw_scene,
    draw_workspace,
    plot_convergence,
    primitive_outline,
    setup_axes,
)

ARM = planar_chain([1.0, 0.8], limits=[(-2, 2)] * 2)


@pytest.fixture
def ax():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


@pytest.mark.parametrize("call, kind, match", [
    (lambda ax: draw_chain(None, ARM, [0, 0]), TypeError, "ax must be matplotlib axes"),
    (lambda ax: draw_chain(ax, None, [0, 0]), TypeError, "chain must be a course.Chain"),
    (lambda ax: draw_chain(ax, ARM, [[0, 0]]), ValueError, "q must have shape"),  # a (1, n) pose
    (lambda ax: draw_chain(ax, ARM, [1.7e308, 0]), ValueError, "q must have entries of magnitude"),
    (lambda ax: draw_chain(ax, ARM, [0, 0], color="no such colour"), ValueError, "color"),
    (lambda ax: draw_chain(ax, ARM, [0, 0], alpha=1.5), ValueError, "alpha"),
    (lambda ax: draw_chain(ax, ARM, [0, 0], linewidth=-1), ValueError, "linewidth"),
    (lambda ax: draw_chain(ax, ARM, [0, 0], linewidth=10**400), ValueError, "linewidth"),
    (lambda ax: draw_chain(ax, ARM, [0, 0], show_end="yes"), ValueError, "show_end"),
    (lambda ax: draw_target(ax, [0, 0, 1]), ValueError, "3D axes .* a target of 3 coordinates"),
    (lambda ax: draw_limits(ax, ARM, [0, 0], radius=np.nan), ValueError, "radius"),
    (lambda ax: draw_limits(ax, ARM, [0, 0], tol=-1), ValueError, "tol"),
    (lambda ax: draw_workspace(ax, ARM, samples=10**12), ValueError, f"samples must be an integer in 1..{MAX_SAMPLES}"),
    (lambda ax: draw_workspace(ax, ARM, samples=0), ValueError, "samples"),
    (lambda ax: draw_workspace(ax, ARM, seed=-1), ValueError, "seed"),
    (lambda ax: draw_manipulability(ax, ARM, [0, 0], scale=np.inf), ValueError, "scale"),
    (lambda ax: plot_convergence(ax, [[1.0, 0.5], [1.0, 0.1]], labels=[]), ValueError, "labels must be a list of 2"),
    (lambda ax: plot_convergence(ax, [[1.0, np.nan]]), ValueError, r"results\[0\]"),
    (lambda ax: plot_convergence(ax, None), TypeError, r"results\[0\]"),
    (lambda ax: plot_convergence(ax, [[1.0, -0.5]]), ValueError, r"results\[0\] must be errors"),
    (lambda ax: plot_convergence(ax, [[1.0]], tol=np.nan), ValueError, "tol"),
    (lambda ax: animate(ARM, np.zeros((0, 2)), ax=ax), ValueError, "Q must have shape .* at least one frame"),
    (lambda ax: animate(ARM, np.zeros((3, 2)), ax=ax, interval=np.inf), ValueError, "interval"),
    (lambda ax: animate(ARM, np.zeros((3, 2)), ax=ax, interval=10**400), ValueError, "interval"),
    (lambda ax: animate(ARM, np.zeros((3, 2)), ax=ax, targets=np.zeros((2, 2))), ValueError, "targets .* frame of Q"),
    (lambda ax: animate(ARM, np.zeros((3, 2)), ax="ax"), TypeError, "ax must be matplotlib axes"),
    (lambda ax: setup_axes(ax, ARM, margin=1e308), ValueError, "margin"),
    (lambda ax: setup_axes(ax, Chain([Joint.revolute(1.0)], dim=3)), ValueError, "3D axes"),
    (lambda ax: draw_frames(ax, np.eye(4)), ValueError, "3D axes"),
    (lambda ax: draw_frames(ax, np.eye(3), alpha=-0.1), ValueError, "alpha"),
    (lambda ax: primitive_outline(None, segments=np.inf), ValueError, "segments"),
    (lambda ax: draw_scene(ax, None, camera=(np.eye(4), np.eye(4), (0, 0, 10, 10))), TypeError, "root"),
    (lambda ax: update_chain({}, ARM, [0, 0]), TypeError, "artists"),
    (lambda ax: update_target(None, [0, 0]), TypeError, "artist"),
])
@pytest.mark.filterwarnings("ignore:overflow encountered in dot:RuntimeWarning")  # (q = 1.7e308, then the error)
def test_malformed_arguments_are_an_error_naming_them(ax, call, kind, match):
    with pytest.raises(kind, match=match):
        call(ax)


def test_a_convergence_plot_of_results_and_of_plain_errors(ax):
    res = solve(ARM, [1.0, 1.0], [0.1, 0.2])
    lines = plot_convergence(ax, [res, [1.0, 0.5, 0.25]], labels=["solve", "by hand"], tol=1e-6)
    assert [line.get_label() for line in lines] == ["solve", "by hand"]
    assert np.allclose(lines[1].get_ydata(), [1.0, 0.5, 0.25])
