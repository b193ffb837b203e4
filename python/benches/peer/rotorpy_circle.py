"""The peer for quadflat's speed comparison: RotorPy (MIT licence, imported, not copied)
flies its Crazyflie model around a 1 m horizontal circle at 0.2 Hz with its SE3 geometric
controller, and this prints simulated steps per wall-clock second and the position RMSE.

usage: python rotorpy_circle.py [SIM_RATE_HZ=1000] [DURATION_S=10]
(needs `pip install rotorpy`; `python/benches/bench.py --peer PYTHON` runs it)
"""
import sys
import time

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.environments import Environment
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor


def main(argv):
    rate = int(argv[1]) if len(argv) > 1 else 1000
    duration = float(argv[2]) if len(argv) > 2 else 10.0
    circle = ThreeDCircularTraj(center=np.zeros(3), radius=np.array([1.0, 1.0, 0.0]), freq=np.array([0.2, 0.2, 0.0]))
    # Start on the circle, level, the rotors at their hover speed.
    start = {"x": np.array([1.0, 0.0, 0.0]), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
             "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.full(4, 1788.53)}
    env = Environment(vehicle=Multirotor(quad_params, initial_state=start), controller=SE3Control(quad_params),
                      trajectory=circle, sim_rate=rate)
    began = time.perf_counter()
    result = env.run(t_final=duration, use_mocap=False, terminate=False, plot=False, animate_bool=False,
                     verbose=False)
    wall = time.perf_counter() - began
    steps = round(duration * rate)
    miss = np.linalg.norm(result["state"]["x"] - result["flat"]["x"], axis=1)
    print(f"rotorpy steps={steps} wall_s={wall:.3f} steps_per_s={steps / wall:.0f} "
          f"rmse_m={np.sqrt(np.mean(miss ** 2)):.4f}")


if __name__ == "__main__":
    main(sys.argv)
