"""The Gymnasium environments of python/uris_gym over the packed vehicle FMU."""

from __future__ import annotations

import json
import math
import os
import struct
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym

import numpy as np
import pytest
from fmpy import read_model_description
from gymnasium.utils.env_checker import check_env

import systems

import uris_gym
import uris_gym.env
from uris_gym import interface, paper
from uris_gym.env import URISEnv
from uris_gym.fmu import VehicleFMU

REPO = Path(__file__).resolve().parents[2]
IDS = ("uris_gym/URIS-v0", "uris_gym/URIS-Discrete-v0")


@pytest.fixture
def make(vehicle_fmu):
    """gym.make on the packed FMU; every env is closed at the end of the test."""
    made = []

    def mk(env_id: str = "uris_gym/URIS-v0", **kwargs):
        env = gym.make(env_id, fmu_path=str(vehicle_fmu), **kwargs)
        made.append(env)
        return env

    yield mk
    for env in made:
        env.close()


def bits(x) -> bytes:
    """Exact bytes of an observation / reward / info: equality means bit-identical."""
    if isinstance(x, np.ndarray):
        return x.tobytes()
    if isinstance(x, dict):
        return b"".join(k.encode() + bits(v) for k, v in sorted(x.items()))
    if isinstance(x, float):
        return struct.pack("<d", x)
    return repr(x).encode()


def rollout(env, seed: int, steps: int, action_seed: int = 0) -> list[bytes]:
    env.action_space.seed(action_seed)
    obs, info = env.reset(seed=seed)
    out = [bits(obs) + bits(info)]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out.append(bits(obs) + bits(float(reward)) + bits(info) + bits((terminated, truncated)))
        if terminated or truncated:
            obs, info = env.reset()
            out.append(bits(obs) + bits(info))
    return out


def open_water(**vehicle) -> dict:
    """A 300 m pool without obstacles, the vehicle in the middle facing north."""
    return {
        "pool": {"min": [0, 0, 0], "max": [300, 300, 20]},
        "obstacles": [],
        "target": {"waypoints": [[150, 150, 5], [160, 150, 5], [160, 160, 5]], "max_speed": 0.2, "speed_period": 240},
        "vehicle": {"position": [140, 150, 5], "heading": 0.0, **vehicle},
    }


# ---------------------------------------------------------------- the Gymnasium contract


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_without_a_warning(make, env_id):
    env = make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


def test_spaces_are_the_documented_layout(make):
    env = make()
    space = env.observation_space
    # the layout uris_gym's docstring documents, read from systems/uris.ssd
    assert env.unwrapped.observation_names == uris_gym.OBSERVATION == uris_gym.env.OBSERVATION == (
        "sonar_0", "sonar_40", "sonar_m40", "sonar_90", "sonar_m90", "sonar_180", "sonar_down",
        "target_visible", "target_x", "target_y", "target_z",
    )  # fmt: skip
    assert space.shape == (11,) and space.dtype == np.float64
    r = 20.0  # camera_range; fields of view ±30° and ±22.5°
    np.testing.assert_allclose(space.low, [0] * 7 + [0, 0, -r * math.sin(math.pi / 6), -r * math.sin(math.pi / 8)])
    np.testing.assert_allclose(space.high, [6] * 7 + [1, r, r * math.sin(math.pi / 6), r * math.sin(math.pi / 8)])
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float64)
    assert env.spec.max_episode_steps == uris_gym.MAX_EPISODE_STEPS == 2000
    assert make("uris_gym/URIS-Discrete-v0").action_space == gym.spaces.MultiDiscrete([45, 11])
    assert make("uris_gym/URIS-Discrete-v0", action_set="obstacle_avoidance").action_space == gym.spaces.MultiDiscrete([25, 7])


def test_bounds_follow_the_parameters_passed_in(make):
    env = make(parameters={"sonar_max_range": 3.5, "camera_range": 10.0})
    assert np.all(env.observation_space.high[:7] == 3.5)
    assert env.observation_space.high[8] == 10.0
    obs, _ = env.reset(seed=2)
    seen = [obs]
    for _ in range(200):
        obs, *_ = env.step(np.array([0.6, 0.0, 0.4]))
        seen.append(obs)
    seen = np.array(seen)
    assert seen[:, :7].max() == 3.5, "a sonar without echo reads the maximum range passed in"
    assert np.all(seen[:, :7] >= 0.0)
    assert all(o in env.observation_space for o in seen)


def test_discrete_actions_are_the_papers_sets(make):
    env = make("uris_gym/URIS-Discrete-v0").unwrapped
    assert env.setpoints([0, 0]) == (-1.0, -1.0, -1.0)
    assert env.setpoints([44, 10]) == (1.0, 1.0, 1.0)
    assert env.setpoints([22, 5]) == (0.0, 0.0, 0.0)  # u = 0 (index 2), r = 0 (index 4)
    assert env.setpoints([9 * 3 + 6, 7]) == (0.5, 0.4, 0.5)
    assert [env.setpoints([0, i])[1] for i in range(11)] == pytest.approx([-1 + 0.2 * i for i in range(11)], abs=1e-15)
    oa = make("uris_gym/URIS-Discrete-v0", action_set="obstacle_avoidance").unwrapped
    assert [oa.setpoints([0, i])[1] for i in range(7)] == [-1.0, -0.6, -0.3, 0.0, 0.3, 0.6, 1.0]
    assert oa.setpoints([5 * 4 + 1, 3]) == (1.0, 0.0, -0.5)
    with pytest.raises(ValueError):
        env.setpoints([45, 0])
    with pytest.raises(ValueError):
        env.setpoints([-1, 0])


def test_continuous_actions_are_clipped_and_must_be_finite(make):
    env = make().unwrapped
    assert env.setpoints(np.array([2.0, -3.0, 0.25])) == (1.0, -1.0, 0.25)
    with pytest.raises(ValueError):
        env.setpoints(np.array([math.nan, 0.0, 0.0]))


# ---------------------------------------------------------------- determinism and seeding


def test_same_seed_same_trajectory_bit_for_bit_other_seed_differs(make):
    a = rollout(make(), seed=7, steps=300)
    b = rollout(make(), seed=7, steps=300)
    c = rollout(make(), seed=8, steps=300)
    assert a == b
    differ = sum(x != y for x, y in zip(a, c))
    assert differ >= 250, f"another seed changed only {differ} of {len(a)} steps"


def test_reseeding_one_env_repeats_its_first_episode(make):
    env = make()
    first = rollout(env, seed=3, steps=120)
    rollout(env, seed=99, steps=50)
    assert rollout(env, seed=3, steps=120) == first


def test_seed_is_the_fmu_seed_and_unseeded_resets_follow_the_generator(make):
    env = make()
    _, info = env.reset(seed=42)
    assert info["fmu_seed"] == 42
    seeds = [env.reset()[1]["fmu_seed"] for _ in range(3)]
    env.reset(seed=42)
    assert [env.reset()[1]["fmu_seed"] for _ in range(3)] == seeds
    assert len(set(seeds)) == 3
    assert env.reset(seed=2**40)[1]["fmu_seed"] == env.reset(seed=2**40)[1]["fmu_seed"]


def test_episode_reaches_the_time_limit_truncated_not_terminated(make):
    env = make(max_episode_steps=30)
    env.reset(seed=1)
    for k in range(30):
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, 1.0]))
        assert not terminated
        assert truncated == (k == 29)
    assert info["time"] == 30.0


# ---------------------------------------------------------------- reward, collisions, termination


def recomputed_critics(obs) -> tuple:
    """The documented critics, from the observation alone."""
    echoes = [s for s in obs[:6] if s < 6.0]
    d = min(echoes) if echoes else math.inf
    oa = lambda q: 0.0 if q > 4.0 else (-1.0 if q > 2.5 else -3.0)  # noqa: E731
    tf = lambda q: -7.0 if q > 9 else (-5.0 if q > 5 else (-3.0 if q > 1 else 0.0))  # noqa: E731
    down = obs[6] if obs[6] < 6.0 else math.inf
    if obs[7] == 1.0:
        return oa(d), oa(down), tf(math.hypot(obs[8] - 4.0, obs[9])), tf(abs(obs[10]))
    return oa(d), oa(down), -7.0, -7.0


def test_reward_is_the_weighted_sum_of_the_papers_critics(make):
    weights = {"oa_h": 0.5, "oa_v": 2.0, "tf_h": 1.0, "tf_v": 0.25}
    env = make(reward_weights=weights)
    env.reset(seed=5)
    env.action_space.seed(5)
    seen_values = {name: set() for name in paper.CRITICS}
    for _ in range(600):
        obs, reward, *_, info = env.step(env.action_space.sample())
        c = recomputed_critics(obs)
        assert tuple(info["critics"][n] for n in paper.CRITICS) == c
        assert reward == pytest.approx(sum(weights[n] * v for n, v in zip(paper.CRITICS, c)), abs=1e-12)
        for n, v in zip(paper.CRITICS, c):
            seen_values[n].add(v)
    # random actions in the pool meet obstacles and lose the target: the critics do vary
    assert len(seen_values["oa_h"]) >= 2 and len(seen_values["tf_h"]) >= 2, seen_values


def test_unknown_reward_weight_is_an_error(vehicle_fmu):
    with pytest.raises(ValueError, match="unknown reward weight"):
        URISEnv(fmu_path=vehicle_fmu, reward_weights={"oa": 1.0})


def test_collisions_are_counted_in_info_and_terminate_only_when_asked(make):
    # full ahead at a wall 4 m away
    wall = open_water(position=[296, 150, 5])
    env = make(scenario=wall, reward_weights={"collision": 10.0, "oa_h": 0, "oa_v": 0, "tf_h": 0, "tf_v": 0})
    env.reset(seed=1)
    total, rewards = 0, []
    for _ in range(40):
        *_, reward, terminated, _, info = env.step(np.array([1.0, 0.0, 0.0]))
        assert not terminated
        total += info["new_collisions"]
        rewards.append(reward)
        assert info["collisions"] == total
    assert total >= 1
    assert sum(rewards) == -10.0 * total

    stop = make(scenario=wall, terminate_on_collision=True)
    stop.reset(seed=1)
    for k in range(40):
        *_, terminated, _, info = stop.step(np.array([1.0, 0.0, 0.0]))
        if terminated:
            break
    assert terminated and info["new_collisions"] >= 1 and k > 0


def test_losing_the_target_terminates_only_when_asked(make):
    def run(**kw):
        env = make(**kw)
        obs, _ = env.reset(seed=1)
        assert obs[7] == 1.0, "the vehicle starts facing the target"
        lost = 0
        for k in range(60):  # spin away from it
            obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, 1.0]))
            lost += obs[7] == 0.0
            if terminated:
                return k, obs, info
        return lost, obs, info

    lost, obs, info = run()
    assert lost >= 30, "spinning for a minute loses the target most of the time, and goes on"
    k, obs, info = run(terminate_on_target_lost=True)
    assert k is not None and obs[7] == 0.0
    assert info["critics"]["tf_h"] == info["critics"]["tf_v"] == -7.0
    assert np.all(obs[8:] == 0.0)


# ---------------------------------------------------------------- scenario and parameters


def test_scenario_and_vehicle_parameters_are_passed_in(make, tmp_path):
    import json

    file = tmp_path / "open.json"
    file.write_text(json.dumps(open_water()))
    env = make(scenario=str(file), parameters={"u_max": 0.25, "sonar_noise_sd": 0.0})
    obs, _ = env.reset(seed=1)
    assert np.all(obs[:6] == 6.0), "open water: no horizontal echo"
    for _ in range(60):
        obs, *_ = env.step(np.array([1.0, 0.0, 0.0]))
    truth = env.unwrapped.ground_truth()
    assert truth["x"] - 140.0 == pytest.approx(0.25 * 60, rel=0.1), "u_max = 0.25 m/s halves the speed"

    # the same scenario as a dict
    env2 = make(scenario=open_water(), parameters={"u_max": 0.25, "sonar_noise_sd": 0.0})
    env2.reset(seed=1)
    for _ in range(60):
        obs2, *_ = env2.step(np.array([1.0, 0.0, 0.0]))
    assert env2.unwrapped.ground_truth() == truth


def test_a_generated_world_is_the_same_as_its_json_file(make, tmp_path):
    import subprocess

    binary = REPO / os.environ.get("CARGO_TARGET_DIR", "target") / "release" / "uris"
    text = subprocess.run([str(binary), "world", "--seed", "3"], check=True, capture_output=True, text=True).stdout
    file = tmp_path / "world3.json"
    file.write_text(text)
    runs = []
    for scenario in ("world:3", str(file)):
        env = make(scenario=scenario)
        obs, _ = env.reset(seed=2)
        seq = [obs]
        for _ in range(50):
            obs, *_ = env.step(np.array([0.5, 0.2, 0.0]))
            seq.append(obs)
        runs.append((np.array(seq), env.unwrapped.ground_truth()))
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1] == runs[1][1]
    start = json.loads(text)["vehicle"]["position"]
    default = make()
    default.reset(seed=2)
    assert default.unwrapped.ground_truth()["x"] != pytest.approx(start[0]), "not the default pool"
    with pytest.raises(ValueError, match="world:SEED"):
        make(scenario="world:x")


@pytest.mark.parametrize(
    "parameters, match",
    [({"no_such": 1.0}, "not a parameter"), ({"seed": 3}, "reset"), ({"u_setpoint": 1.0}, "not a parameter")],
)
def test_bad_parameters_are_errors(vehicle_fmu, parameters, match):
    with pytest.raises(ValueError, match=match):
        URISEnv(fmu_path=vehicle_fmu, parameters=parameters)


# ---------------------------------------------------------------- the interface, read


def test_interface_is_read_from_the_system_description(vehicle_fmu):
    md = read_model_description(str(vehicle_fmu))
    ssd = REPO / "systems" / "uris.ssd"
    it = interface.from_ssd(ssd, md)
    assert it == interface.interface_of(md), "the repository's systems/uris.ssd is the default"
    assert it.setpoints == systems.SETPOINTS
    assert it.observation == systems.SENSORS, "the observation is the sensors in the .ssd's order"
    alone = interface.from_model_description(md)
    assert (alone.setpoints, alone.observation) == (it.setpoints, it.observation), "the FMU alone"
    assert "uris.ssd" in it.source and "modelDescription" in alone.source


def _ssd_with(tmp_path: Path, old: str, new: str) -> Path:
    text = (REPO / "systems" / "uris.ssd").read_text()
    assert old in text
    path = tmp_path / "uris.ssd"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize(
    "old, new, match",
    [
        ('startConnector="sonar_40"', 'startConnector="sonar_41"', r"no variable 'sonar_41'.*uris\.ssd"),
        ('endConnector="w_setpoint"', 'endConnector="x"', r"'x' is a Real output, expected a Real input"),
        ('source="uris_vehicle.fmu"', 'source="other.fmu"', "no component has uris_vehicle.fmu as its source"),
        (
            '<ssd:Connection startElement="vehicle" startConnector="sonar_down" endElement="controller" '
            'endConnector="sonar_down"/>',
            "",
            r"gives 6 sonars .*expected 7",
        ),
    ],
)
def test_a_system_description_the_fmu_does_not_match_is_a_clear_error(vehicle_fmu, tmp_path, old, new, match):
    ssd = _ssd_with(tmp_path, old, new)
    with pytest.raises(interface.InterfaceError, match=match):
        VehicleFMU(vehicle_fmu, ssd=ssd)


def test_an_fmu_without_a_sensor_is_a_clear_error(vehicle_fmu):
    md = read_model_description(str(vehicle_fmu))
    md.modelVariables = [v for v in md.modelVariables if v.name != "target_z"]
    with pytest.raises(interface.InterfaceError, match=r"no variable 'target_z'"):
        interface.from_ssd(REPO / "systems" / "uris.ssd", md)
    with pytest.raises(interface.InterfaceError, match=r"gives 2 camera coordinates"):
        interface.from_model_description(md)


def test_missing_fmu_says_how_to_build_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="cargo run --release -- pack"):
        URISEnv(fmu_path=tmp_path / "nothing.fmu")


# ---------------------------------------------------------------- vector envs


def test_async_vector_env_matches_single_envs(vehicle_fmu, make):
    steps, limit, n = 70, 25, 2  # crosses two episode ends: autoreset included
    kwargs = {"fmu_path": str(vehicle_fmu), "max_episode_steps": limit}
    vec = gym.vector.AsyncVectorEnv([lambda: gym.make("uris_gym/URIS-v0", **kwargs)] * n)
    try:
        actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 3))
        obs, _ = vec.reset(seed=10)
        v_obs, v_rew, v_done = [obs], [], []
        for k in range(steps):
            obs, rew, term, trunc, _ = vec.step(actions[k])
            v_obs.append(obs)
            v_rew.append(rew)
            v_done.append(term | trunc)
    finally:
        vec.close()
    assert sum(d.sum() for d in v_done) == 2 * n

    for i in range(n):
        env = make(max_episode_steps=limit)
        obs, _ = env.reset(seed=10 + i)  # the vector env seeds worker i with seed + i
        s_obs, s_rew, done = [obs], [], False
        for k in range(steps):
            if done:  # the vector env's next-step autoreset: reset obs, reward 0
                obs, _ = env.reset()
                reward, done = 0.0, False
            else:
                obs, reward, term, trunc, _ = env.step(actions[k, i])
                done = term or trunc
            s_obs.append(obs)
            s_rew.append(reward)
        assert all(np.array_equal(a[i], b) for a, b in zip(v_obs, s_obs)), f"worker {i}: observations"
        assert [r[i] for r in v_rew] == s_rew, f"worker {i}: rewards"


# ---------------------------------------------------------------- a learnable task


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_ported_pilot_keeps_the_target_in_view_90_percent_of_2000_steps(make, seed):
    env = make(max_episode_steps=2000)
    pilot = uris_gym.Pilot()
    obs, _ = env.reset(seed=seed)
    in_view, truncated, steps = 0, False, 0
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(pilot(obs))
        assert not terminated
        in_view += obs[7] == 1.0
        steps += 1
    assert steps == 2000
    assert in_view >= 0.9 * steps, f"seed {seed}: target in view {in_view / steps:.1%}"


def test_random_policy_does_not_keep_the_target_in_view(make):
    """The pilot's figure means something: acting at random loses the target."""
    env = make(max_episode_steps=2000)
    env.action_space.seed(1)
    env.reset(seed=1)
    in_view = 0
    for _ in range(2000):
        obs, *_ = env.step(env.action_space.sample())
        in_view += obs[7] == 1.0
    assert in_view < 0.5 * 2000


# ---------------------------------------------------------------- rendering and lifetime


def test_rgb_array_frame_shows_pool_vehicle_target_and_cone(make):
    from uris_gym import render as r

    env = make(render_mode="rgb_array")
    env.reset(seed=1)
    frame = env.render()
    view = env.unwrapped._view
    assert frame.dtype == np.uint8 and frame.shape == (view.height, view.width, 3)
    assert frame.shape[:2] == (32 * 16, 22 * 16), "30 m north × 20 m east pool, 1 m margin, 16 px/m"
    g = env.unwrapped.ground_truth()

    def at(x, y):
        row, col = view._pixel(x, y)
        return tuple(frame[int(row), int(col)])

    side = g["psi"] + math.pi / 2  # half a radius to starboard of the centre: clear of the heading tick
    assert at(g["x"] + 0.12 * math.cos(side), g["y"] + 0.12 * math.sin(side)) == r.VEHICLE
    assert at(g["target_world_x"], g["target_world_y"]) == r.TARGET_SEEN
    assert at(10.0, 6.0) in (r.OBSTACLE, r.OBSTACLE_AT_DEPTH), "the pillar at (10, 6)"
    assert at(29.5, 19.5) == r.WATER, "the pool's north-east corner, out of the camera's range"
    assert at(-0.5, -0.5) == r.WALL
    # the camera cone: 2 m ahead of the vehicle (clear of beams) is blended, not plain water
    ahead = at(g["x"] + 2.0 * math.cos(g["psi"] + 0.3), g["y"] + 2.0 * math.sin(g["psi"] + 0.3))
    assert ahead != r.WATER and ahead != r.VEHICLE
    behind = at(g["x"] - 2.0 * math.cos(g["psi"] + 0.3), g["y"] - 2.0 * math.sin(g["psi"] + 0.3))
    assert behind == r.WATER
    for _ in range(20):
        env.step(np.array([1.0, 0.0, 0.5]))
    assert not np.array_equal(env.render(), frame)


def test_render_without_render_mode_returns_none(make):
    env = make()
    env.reset(seed=1)
    assert env.unwrapped.render() is None


def test_close_frees_the_fmu_instance(vehicle_fmu):
    calls = []
    env = URISEnv(fmu_path=vehicle_fmu, fmi_call_logger=calls.append)
    env.reset(seed=1)
    env.step(np.zeros(3))
    unpacked = Path(env.fmu._dir)
    assert unpacked.is_dir()
    assert any("fmi2DoStep" in c for c in calls) and not any("fmi2FreeInstance" in c for c in calls)
    env.close()
    assert any("fmi2Terminate" in c for c in calls)
    assert any("fmi2FreeInstance" in c for c in calls)
    assert env.fmu.freed and not unpacked.exists()
    env.close()  # twice is fine
    with pytest.raises(RuntimeError, match="freed"):
        env.step(np.zeros(3))
    with pytest.raises(RuntimeError, match="freed"):
        env.reset(seed=1)


def test_many_envs_in_one_process_are_independent(make):
    a, b = make(), make()
    ra = rollout(a, seed=4, steps=50)
    a2 = make()
    # interleaving another instance's steps changes nothing
    a2.reset(seed=4)
    b.reset(seed=5)
    a2.action_space.seed(0)
    out = [ra[0]]
    for _ in range(50):
        b.step(b.action_space.sample())
        obs, reward, terminated, truncated, info = a2.step(a2.action_space.sample())
        out.append(bits(obs) + bits(float(reward)) + bits(info) + bits((terminated, truncated)))
    assert out == ra


# ---------------------------------------------------------------- the example and the benchmark


def test_q_learning_example_runs(tmp_path):
    r = subprocess.run(
        [sys.executable, str(REPO / "python" / "examples" / "q_learning.py"), "--steps", "3000", "--seed", "1"],
        capture_output=True,
        text=True,
        env={**os.environ},
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "greedy evaluation" in r.stdout, r.stdout


def test_bench_runs_briefly():
    r = subprocess.run(
        [sys.executable, "-m", "uris_gym.bench", "--steps", "500", "--repeats", "1", "--vector-steps", "200"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    for line in ("FMU alone", "one env", "AsyncVectorEnv"):
        assert line in r.stdout, r.stdout
