"""Headless frames of a simulation with PyBullet's TinyRenderer (CPU, no display).

The camera is fixed in the palm frame, so frames of runs at any palm inclination look alike.
`funnels/images.py` writes them to PNG and GIF.
"""

from __future__ import annotations

import numpy as np

from hand.bullet import pb
from hand.simulation import HandSimulation

DEFAULT_EYE_PALM = np.array([0.16, -0.20, 0.20])
DEFAULT_TARGET_PALM = np.array([0.0, 0.03, 0.025])


def render_frame(sim: HandSimulation, width: int = 480, height: int = 360,
                 eye_palm: np.ndarray = DEFAULT_EYE_PALM, target_palm: np.ndarray = DEFAULT_TARGET_PALM) -> np.ndarray:
    """An RGB image (height, width, 3) of the scene, seen from a camera fixed to the palm."""
    origin, palm = sim.palm_pose_world()
    x = sim.world_scale  # PyBullet's lengths
    eye = (origin + palm.apply(eye_palm)) * x
    target = (origin + palm.apply(target_palm)) * x
    up = palm.apply([0.0, 0.0, 1.0])
    view = sim.client.computeViewMatrix(list(eye), list(target), list(up))
    projection = sim.client.computeProjectionMatrixFOV(fov=40, aspect=width / height, nearVal=0.01 * x,
                                                       farVal=2.0 * x)
    _, _, rgba, _, _ = sim.client.getCameraImage(width, height, view, projection, renderer=pb.ER_TINY_RENDERER,
                                                 lightDirection=list(palm.apply([0.3, -0.4, 1.0])), shadow=0)
    return np.asarray(rgba, np.uint8).reshape(height, width, 4)[:, :, :3]


def render_world(sim: HandSimulation, eye: np.ndarray, target: np.ndarray, width: int = 480,
                 height: int = 360) -> np.ndarray:
    """An RGB image from a camera fixed in the world (for scenes where the hand moves)."""
    view = sim.client.computeViewMatrix(list(eye), list(target), [0.0, 0.0, 1.0])
    projection = sim.client.computeProjectionMatrixFOV(fov=45, aspect=width / height, nearVal=0.01, farVal=3.0)
    _, _, rgba, _, _ = sim.client.getCameraImage(width, height, view, projection, renderer=pb.ER_TINY_RENDERER,
                                                 lightDirection=[0.3, -0.4, 1.0], shadow=0)
    return np.asarray(rgba, np.uint8).reshape(height, width, 4)[:, :, :3]
