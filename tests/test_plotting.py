"""course.plotting: moving the artists of a 3D chain through matplotlib's public API."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from course import Chain, Joint  # noqa: E402
from course.plotting import draw_chain, draw_target, update_chain, update_target  # noqa: E402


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
