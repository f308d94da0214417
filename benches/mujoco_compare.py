"""MuJoCo on pead's task, for issue 23's comparison: the `paper-isotropic` cell (the plant the
issue's MuJoCo model copied) as an MJCF model, driven by pead's controller with fixed K̂, timed
per control step on one thread, with its worst contact penetration. A benchmark, not a test.

    .venv/bin/pip install mujoco
    .venv/bin/python benches/mujoco_compare.py [--dt-s 0.00025] [--episodes 8] [--seed 0]

Model (SI units; docs/physics.md, "Bodies and joints", "Episode"): the block as cuboid strips
around three 10 mm holes 30 mm deep on a 10 mm floor; the peg group (three 9.9 mm steel pegs,
69.2 g) a child of a mocap flange through three slide and three hinge joints at the sensor
point, stiffness 1e5 N/m and 400 N·m/rad, damping 0.7 of critical on each joint's own mass
(`mj_fullM` at the start); contacts μ 0.3, solref (2·dt, 1), MuJoCo's floor for its time
constant; the Newton solver. The wrench on the flange is minus the joints' spring and damper
forces, tared on the hanging pegs. Each 50 ms control step: p_c = K̂·F (A = I, mm/N and
rad/(N·m)), the planner's −0.6 mm, the command interpolated every millisecond as pead does;
success at 29.9 mm deep, overload at |F| > 100 N or |M| > 5 N·m. The 20 ms reset approach to
the erroneous command (±0.2 mm, ±0.5° per axis) is timed as part of the episode.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from pead.config import PeadConfig

MM = 1e-3
#: The plant, from its owner: the preset the issue's MuJoCo model copied (sensor point and
#: compliance centre at the layout's centre at the peg roots, isotropic coupling, no sensor model).
CFG = PeadConfig.preset("paper-isotropic").to_dict()
_PEGS_MM = np.array(CFG["geometry.peg_positions_mm"])
HOLES_MM = [tuple(xy) for xy in _PEGS_MM - (_PEGS_MM.min(0) + _PEGS_MM.max(0)) / 2]  # bbox centre at 0
PEG_SIDE_MM, HOLE_SIDE_MM = CFG["geometry.peg_side_mm"], CFG["geometry.hole_side_mm"]
DEPTH_MM, FLOOR_MM = CFG["geometry.hole_depth_mm"], CFG["geometry.floor_thickness_mm"]
MARGIN_MM, DENSITY = CFG["geometry.block_margin_mm"], CFG["geometry.peg_density_kg_m3"]
K_HAT = np.array(CFG["compliance.k_hat"])  # mm/N, rad/(N·m); A = I, F_ref = 0, fixed K̂ (a = 0)
STIFF = CFG["physics.coupling_stiffness"]
ZETA = np.array(CFG["physics.coupling_damping_ratios"])
CONTROL_S, SUB_S, APPROACH_S = CFG["physics.control_period_s"], CFG["physics.dt_s"], CFG["init.approach_s"]
TARGET_MM, TOL_MM = CFG["planner.target_depth_mm"], CFG["episode.success_tolerance_mm"]
START_MM = CFG["init.initial_depth_mm"]
STEP_MM = TARGET_MM / CFG["planner.target_steps"]
F_LIMIT_N, M_LIMIT_NM = CFG["episode.force_limit_n"], CFG["episode.moment_limit_nm"]
POS_ERR_MM, ROT_ERR_RAD = CFG["init.position_error_mm"], CFG["init.rotation_error_rad"]
MAX_STEPS = int(CFG["episode.max_steps"])


def _box(name: str, lo: tuple[float, float, float], hi: tuple[float, float, float]) -> str:
    c = [(a + b) / 2 * MM for a, b in zip(lo, hi)]
    h = [(b - a) / 2 * MM for a, b in zip(lo, hi)]
    return f'<geom name="{name}" type="box" pos="{c[0]} {c[1]} {c[2]}" size="{h[0]} {h[1]} {h[2]}"/>'


def block_geoms() -> list[str]:
    """Cuboid strips: y bands without holes span x; a band with holes is cut into x segments."""
    half = HOLE_SIDE_MM / 2
    xs = (min(x for x, _ in HOLES_MM) - half - MARGIN_MM, max(x for x, _ in HOLES_MM) + half + MARGIN_MM)
    ys = sorted({y for _, y in HOLES_MM})
    edges = [min(ys) - half - MARGIN_MM]
    for y in ys:
        edges += [y - half, y + half]
    edges.append(max(ys) + half + MARGIN_MM)
    out, k = [], 0
    for i in range(len(edges) - 1):
        y0, y1 = edges[i], edges[i + 1]
        holes = sorted(x for x, y in HOLES_MM if abs(y - (y0 + y1) / 2) < 1e-9)
        cuts = [xs[0]] + [v for x in holes for v in (x - half, x + half)] + [xs[1]]
        for j in range(0, len(cuts), 2):
            out.append(_box(f"strip{k}", (cuts[j], y0, -DEPTH_MM), (cuts[j + 1], y1, 0.0)))
            k += 1
    out.append(_box("floor", (xs[0], edges[0], -DEPTH_MM - FLOOR_MM), (xs[1], edges[-1], -DEPTH_MM)))
    return out


def mjcf(dt_s: float) -> str:
    h = PEG_SIDE_MM / 2 * MM
    pegs = "".join(f'<geom type="box" pos="{x * MM} {y * MM} {-DEPTH_MM / 2 * MM}" size="{h} {h} {DEPTH_MM / 2 * MM}" '
                   f'density="{DENSITY}"/>' for x, y in HOLES_MM)
    joints = "".join(f'<joint name="{n}" type="{t}" axis="{a}" stiffness="{k}"/>' for n, t, a, k in zip(
        ("x", "y", "z", "rx", "ry", "rz"), ("slide",) * 3 + ("hinge",) * 3, ("1 0 0", "0 1 0", "0 0 1") * 2, STIFF))
    root_z = (DEPTH_MM - START_MM) * MM  # peg roots: tips START_MM deep
    return f"""<mujoco>
  <option timestep="{dt_s}" solver="Newton" integrator="implicitfast" cone="pyramidal" gravity="0 0 {-CFG["physics.gravity_m_s2"]}"/>
  <default><geom friction="{CFG["physics.friction"]} 0.005 0.0001" solref="{2 * dt_s} 1" condim="3" density="0"/></default>
  <worldbody>
    {''.join(block_geoms())}
    <body name="flange" mocap="true" pos="0 0 {root_z}">
      <body name="pegs">{joints}{pegs}</body>
    </body>
  </worldbody>
</mujoco>"""


class Cell:
    def __init__(self, dt_s: float):
        import mujoco

        self.mj = mujoco
        self.m = mujoco.MjModel.from_xml_string(mjcf(dt_s))
        self.d = mujoco.MjData(self.m)
        mujoco.mj_forward(self.m, self.d)
        full = np.zeros((self.m.nv, self.m.nv))
        mujoco.mj_fullM(self.m, self.d, full)
        self.m.dof_damping[:] = 2 * ZETA * np.sqrt(np.array(STIFF) * np.diag(full))
        self.n_sub = round(SUB_S / dt_s)
        self.home = self.d.mocap_pos[0].copy()
        self.pegs = self.m.body("pegs").id
        self.settle()
        self.physics_s = 0.0

    def _quat(self, rotvec: np.ndarray) -> np.ndarray:
        q, angle = np.array([1.0, 0, 0, 0]), float(np.linalg.norm(rotvec))
        if angle > 0:
            self.mj.mju_axisAngle2Quat(q, rotvec / angle, angle)
        return q

    def wrench(self) -> np.ndarray:
        """On the flange, sensor frame: minus the joints' spring and damper forces on the pegs."""
        return -(self.d.qfrc_spring + self.d.qfrc_damper)[:6].copy()

    def settle(self) -> None:
        for _ in range(round(0.2 / self.m.opt.timestep)):
            self.mj.mj_step(self.m, self.d)
        self.tare = self.wrench()
        self.settled = (self.d.qpos.copy(), self.d.qvel.copy())

    def drive(self, pos0, quat0, pos1, quat1, seconds: float) -> tuple[bool, float]:
        """Moves the flange at constant speed, the command updated every SUB_S; returns (arrived,
        worst penetration in m). Stops at the target depth (pead's guarded move). The poses are
        computed before the loop, so that the loop is MuJoCo's steps and little else."""
        mj, m, d = self.mj, self.m, self.d
        subs = round(seconds / SUB_S)
        s = np.arange(1, subs + 1)[:, None] / subs
        poses = pos0 + s * (pos1 - pos0)
        quats = _slerp(quat0, quat1, s)
        z_stop = (DEPTH_MM - (TARGET_MM - TOL_MM)) * MM
        pen = 0.0
        for p, q in zip(poses, quats):
            d.mocap_pos[0] = p
            d.mocap_quat[0] = q
            t0 = time.perf_counter()
            mj.mj_step(m, d, nstep=self.n_sub)
            self.physics_s += time.perf_counter() - t0
            if d.ncon:
                pen = max(pen, -float(d.contact.dist[: d.ncon].min()))
            if d.xpos[self.pegs, 2] <= z_stop:
                return True, pen
        return False, pen

    def episode(self, rng: np.random.Generator, max_steps: int = MAX_STEPS) -> dict:
        d = self.d
        d.qpos[:], d.qvel[:] = self.settled
        d.mocap_pos[0], d.mocap_quat[0] = self.home, [1, 0, 0, 0]
        self.mj.mj_forward(self.m, d)
        err = np.concatenate([rng.uniform(-1, 1, 3) * POS_ERR_MM * MM, rng.uniform(-1, 1, 3) * ROT_ERR_RAD])
        pos, quat = self.home + err[:3], self._quat(err[3:])
        # The reset period: hold, then the approach to the erroneous command over its last 20 ms.
        self.drive(self.home, np.array([1.0, 0, 0, 0]), self.home, np.array([1.0, 0, 0, 0]), CONTROL_S - APPROACH_S)
        _, pen = self.drive(self.home, np.array([1.0, 0, 0, 0]), pos, quat, APPROACH_S)
        for step in range(1, max_steps + 1):
            f = self.wrench() - self.tare
            if np.linalg.norm(f[:3]) > F_LIMIT_N or np.linalg.norm(f[3:]) > M_LIMIT_NM:
                return {"success": False, "steps": step, "pen_m": pen}
            pc = K_HAT * f  # A = I: away from the contact; in the tool frame, the planner's step in the hole's
            rot = np.zeros(9)
            self.mj.mju_quat2Mat(rot, quat)
            new_pos = pos + rot.reshape(3, 3) @ (pc[:3] * MM) + np.array([0, 0, -STEP_MM * MM])
            new_quat = np.zeros(4)
            self.mj.mju_mulQuat(new_quat, quat, self._quat(pc[3:]))
            arrived, p = self.drive(pos, quat, new_pos, new_quat, CONTROL_S)
            pen, pos, quat = max(pen, p), new_pos, new_quat
            if arrived:
                return {"success": True, "steps": step, "pen_m": pen}
        return {"success": False, "steps": max_steps, "pen_m": pen}


def _slerp(a: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Unit quaternions from a to b at the fractions s (a column)."""
    dot = float(np.clip(np.dot(a, b), -1.0, 1.0))
    if dot > 0.9999995:
        q = a + s * (b - a)
    else:
        th = np.arccos(dot)
        q = (np.sin((1 - s) * th) * a + np.sin(s * th) * b) / np.sin(th)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dt-s", type=float, default=0.00025, help="MuJoCo's step (default 0.25 ms)")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    cell = Cell(args.dt_s)
    rng = np.random.default_rng(args.seed)
    cell.physics_s = 0.0
    t0 = time.perf_counter()
    eps = [cell.episode(rng) for _ in range(args.episodes)]
    wall = time.perf_counter() - t0
    steps = sum(e["steps"] for e in eps)
    # With the controller and the interpolation in Python, as a user drives it; and MuJoCo's
    # own share, the rate with no Python at all.
    print(json.dumps({"dt_s": args.dt_s, "episodes": args.episodes, "ctrl_steps": steps,
                      "ctrl_steps_per_s_1t": round(steps / wall, 1),
                      "ctrl_steps_per_s_1t_mj_step_only": round(steps / cell.physics_s, 1),
                      "success": sum(e["success"] for e in eps) / len(eps),
                      "max_penetration_um": round(max(e["pen_m"] for e in eps) * 1e6, 2)}))


if __name__ == "__main__":
    main()
