#!/usr/bin/env python3
"""The default cell's clasps in MuJoCo, for a side-by-side speed comparison with handclasp.

The same two arms and tools (robots/ur5e.urdf with robots/probe.urdf, robots/kr6r900sixx.urdf
with robots/gripper.urdf, loaded by MuJoCo's own URDF importer), B's base where the default
scene puts it, and the clasps a handclasp run made: each clasp's joint readings
(readings.csv of `handclasp run`) are the two arms' targets. Per clasp, as in the testbed: A
moves to its clasp pose while B moves to a stand-off 80 mm back along its approach axis
(smoothstep moves timed by 0.9 of the URDF speed limits, at least 0.2 s); B approaches in
0.4 s with the gripper half open (12 mm); the fingers close at 0.09 m/s and then push with
8 N each; the clasp settles until both tool points move less than 10 um over 0.1 s twice
(3 s at most); the fingers open (0.1 s), B backs off to its stand-off (0.2 s) and then
another 0.2 s move. A clasp counts as held when both fingers touch the ball at the read.

MuJoCo's own idiom, not Rapier's: position actuators (kp 5000 N m/rad, critically damped
through kv, `implicitfast` integrator), 0.1 kg m^2 of armature on the arm joints and
0.01 kg on the fingers (what MuJoCo arm models carry so that servos are stable at a
millisecond step), gravity compensated on every body (`gravcomp`), soft contacts at MuJoCo's defaults, finger friction 0.5.

Prints one JSON object: steps, simulated and wall time, per-step times (all steps, and the
steps while the fingers touch the ball), per-clasp wall time, clasps held.

usage: mujoco_cell.py READINGS_CSV [--dt S] [--robots DIR]
"""

import argparse
import csv
import json
import math
import os
import time
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def rpy_quat(roll, pitch, yaw):
    """URDF rpy (fixed x, y, z) as a MuJoCo quaternion (w x y z)."""
    q = np.zeros(4)
    mat = np.zeros(9)
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    mat[:] = (rz @ ry @ rx).reshape(9)
    mujoco.mju_mat2Quat(q, mat)
    return q


def speed_limits(urdf):
    return {
        j.get("name"): float(j.find("limit").get("velocity"))
        for j in ET.parse(urdf).getroot().iter("joint")
        if j.get("type") in ("revolute", "continuous") and j.find("limit") is not None
    }


def build(robots, dt):
    spec = mujoco.MjSpec()
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.compiler.fusestatic = False

    def arm(prefix, urdf, tool, tool_root, pos, quat):
        a = mujoco.MjSpec.from_file(os.path.join(robots, urdf))
        t = mujoco.MjSpec.from_file(os.path.join(robots, tool))
        a.body("tool0").add_frame().attach_body(t.body(tool_root), "tool/", "")
        spec.worldbody.add_frame(pos=pos, quat=quat).attach_body(a.body("base_link"), prefix, "")

    arm("a/", "ur5e.urdf", "probe.urdf", "probe_mount", [0, 0, 0], [1, 0, 0, 0])
    arm("b/", "kr6r900sixx.urdf", "gripper.urdf", "gripper_mount", [1.2, 0.15, 0.02],
        rpy_quat(math.radians(-0.8), math.radians(1.5), math.radians(150.0)))

    kp = 5000.0
    for b in spec.bodies:
        b.gravcomp = 1.0
    for j in spec.joints:
        if "finger" in j.name:
            j.armature = 0.01
            j.damping = [5.0, 0.0, 0.0]
            spec.add_actuator(name=j.name + "/pos", target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[200.0] + [0] * 9,
                              biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0, -200.0, -10.0] + [0] * 7)
            spec.add_actuator(name=j.name + "/force", target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[1.0] + [0] * 9)
        else:
            j.armature = 0.1
            kv = 2.0 * math.sqrt(kp * 0.5)
            spec.add_actuator(name=j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              gaintype=mujoco.mjtGain.mjGAIN_FIXED, gainprm=[kp] + [0] * 9,
                              biastype=mujoco.mjtBias.mjBIAS_AFFINE, biasprm=[0, -kp, -kv] + [0] * 7)
    for g in spec.geoms:
        g.friction = [0.5, 0.005, 0.0001]
        # contacts between the robots only (each arm's own links and fingers do not collide,
        # as in the testbed, where a multibody's self-contacts are off)
        a_side = mujoco_body_prefix(spec, g) == "a/"
        g.contype, g.conaffinity = (1, 2) if a_side else (2, 1)
    return spec.compile()


def mujoco_body_prefix(spec, geom):
    """The robot prefix ("a/" or "b/") of the body a geom belongs to."""
    return geom.parent.name[:2]


def smoothstep(s):
    s = min(max(s, 0.0), 1.0)
    return s * s * (3 - 2 * s)


class Cell:
    def __init__(self, model, limits):
        self.m, self.d = model, mujoco.MjData(model)
        m = model
        self.a_joints = [m.joint(f"a/{n}").id for n in limits["a"]]
        self.b_joints = [m.joint(f"b/{n}").id for n in limits["b"]]
        self.a_act = [m.actuator(f"a/{n}").id for n in limits["a"]]
        self.b_act = [m.actuator(f"b/{n}").id for n in limits["b"]]
        self.v_a = list(limits["a"].values())
        self.v_b = list(limits["b"].values())
        fingers = ["b/tool/finger_1_joint", "b/tool/finger_2_joint"]
        self.f_pos = [m.actuator(f + "/pos").id for f in fingers]
        self.f_force = [m.actuator(f + "/force").id for f in fingers]
        self.f_bodies = {m.body("b/tool/finger_1").id, m.body("b/tool/finger_2").id}
        self.ball = m.body("a/tool/probe_tcp").id
        self.tcp_b = m.body("b/tool/clasp_tcp").id
        self.steps = 0
        self.contact_steps = 0
        self.contact_wall = 0.0
        self.step_wall = 0.0
        self.f_qadr = [m.jnt_qposadr[m.joint(f).id] for f in fingers]
        self.gripping = False
        self.fingers(0.012, 0.0)

    def qa(self):
        return np.array([self.d.qpos[self.m.jnt_qposadr[j]] for j in self.a_joints])

    def qb(self):
        return np.array([self.d.qpos[self.m.jnt_qposadr[j]] for j in self.b_joints])

    def fingers(self, target, force):
        """Position target (m) for both fingers, or (force > 0) a grip: each finger pushed
        with `force` (N), its position servo then following it (a damper only)."""
        self.gripping = force > 0.0
        for a in self.f_pos:
            self.d.ctrl[a] = target
        for a in self.f_force:
            self.d.ctrl[a] = force

    def touching(self):
        touch = set()
        for c in self.d.contact[: self.d.ncon]:
            b1, b2 = self.m.geom_bodyid[c.geom1], self.m.geom_bodyid[c.geom2]
            if self.ball in (b1, b2):
                other = b2 if b1 == self.ball else b1
                if other in self.f_bodies:
                    touch.add(other)
        return len(touch)

    def step(self):
        if self.gripping:
            for a, adr in zip(self.f_pos, self.f_qadr):
                self.d.ctrl[a] = self.d.qpos[adr]
        in_contact = self.touching() > 0
        t0 = time.perf_counter()
        mujoco.mj_step(self.m, self.d)
        dt = time.perf_counter() - t0
        self.step_wall += dt
        if in_contact:
            self.contact_wall += dt
            self.contact_steps += 1
        self.steps += 1

    def move(self, qa_to=None, qb_to=None, duration=None):
        qa0, qb0 = self.targets()
        qa_to = qa0 if qa_to is None else qa_to
        qb_to = qb0 if qb_to is None else qb_to
        if duration is None:
            da = max(1.5 * abs(b - a) / (0.9 * v) for a, b, v in zip(qa0, qa_to, self.v_a))
            db = max(1.5 * abs(b - a) / (0.9 * v) for a, b, v in zip(qb0, qb_to, self.v_b))
            duration = max(0.2, da, db)
        n = max(1, round(duration / self.m.opt.timestep))
        for k in range(1, n + 1):
            s = smoothstep(k / n)
            self.set_targets(qa0 + s * (qa_to - qa0), qb0 + s * (qb_to - qb0))
            self.step()

    def targets(self):
        return (np.array([self.d.ctrl[a] for a in self.a_act]), np.array([self.d.ctrl[a] for a in self.b_act]))

    def set_targets(self, qa, qb):
        for a, q in zip(self.a_act, qa):
            self.d.ctrl[a] = q
        for a, q in zip(self.b_act, qb):
            self.d.ctrl[a] = q

    def hold(self, seconds):
        for _ in range(max(1, round(seconds / self.m.opt.timestep))):
            self.step()

    def settle(self, window=0.1, tol=1e-5, timeout=3.0):
        n = max(1, round(window / self.m.opt.timestep))
        still, t = 0, 0.0
        last = (self.d.xpos[self.ball].copy(), self.d.xpos[self.tcp_b].copy())
        while t < timeout:
            for _ in range(n):
                self.step()
            t += n * self.m.opt.timestep
            now = (self.d.xpos[self.ball].copy(), self.d.xpos[self.tcp_b].copy())
            moved = max(np.linalg.norm(now[0] - last[0]), np.linalg.norm(now[1] - last[1]))
            last = now
            still = still + 1 if moved < tol else 0
            if still >= 2:
                return True
        return False


def standoff(model, q_b, b_joints, tcp, back_m=0.08):
    """B's joints with its clasp point `back_m` back along its approach axis (damped least squares)."""
    d = mujoco.MjData(model)
    adr = [model.jnt_qposadr[j] for j in b_joints]
    dofs = [model.jnt_dofadr[j] for j in b_joints]
    d.qpos[adr] = q_b
    mujoco.mj_kinematics(model, d)
    target_p = d.xpos[tcp] - back_m * d.xmat[tcp].reshape(3, 3)[:, 2]
    target_r = d.xmat[tcp].reshape(3, 3).copy()
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for _ in range(50):
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        err_p = target_p - d.xpos[tcp]
        r = d.xmat[tcp].reshape(3, 3)
        err_r = 0.5 * sum(np.cross(r[:, i], target_r[:, i]) for i in range(3))
        if np.linalg.norm(err_p) < 1e-7 and np.linalg.norm(err_r) < 1e-7:
            break
        mujoco.mj_jacBody(model, d, jp, jr, tcp)
        j = np.vstack([jp[:, dofs], jr[:, dofs]])
        e = np.concatenate([err_p, err_r])
        d.qpos[adr] += j.T @ np.linalg.solve(j @ j.T + 1e-6 * np.eye(6), e)
    return np.array([d.qpos[a] for a in adr])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("readings")
    ap.add_argument("--dt", type=float, default=1.0 / 240.0)
    ap.add_argument("--robots", default=os.path.join(HERE, "..", "..", "robots"))
    args = ap.parse_args()
    with open(args.readings) as f:
        rows = list(csv.DictReader(f))
    limits = {
        "a": speed_limits(os.path.join(args.robots, "ur5e.urdf")),
        "b": speed_limits(os.path.join(args.robots, "kr6r900sixx.urdf")),
    }
    model = build(args.robots, args.dt)
    cell = Cell(model, limits)
    home_a = np.array([0.0, -1.5707963, 1.5707963, -1.5707963, -1.5707963, 0.0])
    home_b = np.array([0.0, -1.5707963, 1.5707963, 0.0, 0.5, 0.0])
    for q, j in list(zip(home_a, cell.a_joints)) + list(zip(home_b, cell.b_joints)):
        cell.d.qpos[model.jnt_qposadr[j]] = q
    cell.set_targets(home_a, home_b)
    mujoco.mj_forward(model, cell.d)
    clasps = [
        (np.array([float(r["a." + n]) for n in limits["a"]]), np.array([float(r["b." + n]) for n in limits["b"]]))
        for r in rows
    ]
    plans = [(qa, qb, standoff(model, qb, cell.b_joints, cell.tcp_b)) for qa, qb in clasps]
    held = 0
    wall0 = time.perf_counter()
    for qa, qb, qs in plans:
        cell.move(qa_to=qa, qb_to=qs)
        cell.move(qb_to=qb, duration=0.4)
        # close at 0.09 m/s until both fingers touch the ball, then grip
        target = 0.012
        while cell.touching() < 2 and target < 0.042:
            target = min(0.042, target + 0.09 * args.dt)
            cell.fingers(target, 0.0)
            cell.step()
        cell.fingers(0.0, 8.0)
        settled = cell.settle()
        held += int(settled and cell.touching() == 2)
        cell.fingers(0.012, 0.0)
        cell.hold(0.1)
        cell.move(qb_to=qs, duration=0.2)
        cell.move(qb_to=qs, duration=0.2)
    wall = time.perf_counter() - wall0
    print(json.dumps({
        "mujoco": mujoco.__version__,
        "dt_s": args.dt,
        "clasps": len(plans),
        "held": held,
        "steps": cell.steps,
        "sim_time_s": cell.steps * args.dt,
        "wall_s": wall,
        "wall_per_clasp_s": wall / max(1, len(plans)),
        "wall_per_step_us": 1e6 * wall / max(1, cell.steps),
        "mj_step_us": 1e6 * cell.step_wall / max(1, cell.steps),
        "contact_steps": cell.contact_steps,
        "mj_step_in_contact_us": 1e6 * cell.contact_wall / max(1, cell.contact_steps),
    }))


if __name__ == "__main__":
    main()
