"""pytest deploy/ray: 1, 2 and 4 shards run as Ray tasks on a local 2-CPU
cluster give the same map, byte for byte, as one slowlight process.
Needs `pip install ray pytest` and a release build (SLOWLIGHT or
target/release/slowlight). Not part of `cargo test`."""

import os
import pathlib
import shutil
import subprocess

import pytest
import ray

import shards

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("SLOWLIGHT", str(ROOT / "target/release/slowlight"))
ARGS = ["cornell.tpm", "200k", "2.99792458e11", "-apr", "9", "cornell.rad"]


@pytest.fixture(scope="module", autouse=True)
def cluster():
    os.environ["SLOWLIGHT"] = BIN
    ray.init(num_cpus=2, include_dashboard=False, runtime_env={"env_vars": {"SLOWLIGHT": BIN}})
    yield
    ray.shutdown()


def workdir(tmp_path, name):
    d = tmp_path / name
    d.mkdir()
    shutil.copy(ROOT / "examples/cornell/cornell.rad", d)
    return d


@pytest.mark.parametrize("n", [1, 2, 4])
def test_ray_shards_equal_one_process(tmp_path, n):
    one = workdir(tmp_path, "one")
    subprocess.run([BIN, "--threads", "1", "mkpmap", "-fo+", "-apt", *ARGS], cwd=one, check=True, capture_output=True)
    many = workdir(tmp_path, "many")
    out = shards.run(n, ARGS, str(many), threads=1)
    assert pathlib.Path(out).read_bytes() == (one / "cornell.tpm").read_bytes()
