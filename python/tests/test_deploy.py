"""The cluster files of ``deploy/`` run as written (issue #17): the Slurm array script, given
each task's ``SLURM_ARRAY_TASK_ID``, and the Kubernetes Indexed Job's container command, given
each pod's ``JOB_COMPLETION_INDEX``, together write the sweep's table; the merge finds every
run there. (No Slurm or Kubernetes runs here: the scripts are run the way those schedulers
run them, with the variables they set.)"""

import os
import pathlib
import subprocess

import pandas as pd
import yaml

import walker

ROOT = pathlib.Path(__file__).resolve().parents[2]
SPEC = {
    "base": "assets/scenarios/nominal.toml",
    "steps": 2,
    "push": {"step": 0, "duration_s": 0.2},
    "axis": [
        {"field": "push.force", "from": -50.0, "to": 50.0, "count": 5},
        {"field": "push.onset_phase", "values": [0.0, 0.5]},
    ],
}


def spec_file(tmp_path: pathlib.Path) -> pathlib.Path:
    path = tmp_path / "spec.toml"
    path.write_text(walker._walker.sweep_toml(SPEC))
    return path


def merged(walker_bin: str, out: pathlib.Path) -> pd.DataFrame:
    subprocess.run([walker_bin, "sweep", "--merge", str(out)], check=True, cwd=ROOT, capture_output=True)
    return walker.read_sweep(out)


def test_the_slurm_array_script_writes_the_whole_table(tmp_path, walker_bin):
    spec, out = spec_file(tmp_path), tmp_path / "slurm"
    tasks = 4
    for task in range(tasks):
        env = {
            **os.environ,
            "WALKER": walker_bin,
            "SLURM_ARRAY_TASK_ID": str(task),
            "SLURM_ARRAY_TASK_COUNT": str(tasks),
            "SLURM_CPUS_PER_TASK": "1",
        }
        subprocess.run(
            ["bash", str(ROOT / "deploy/slurm/sweep.sbatch"), str(spec), str(out)],
            check=True,
            cwd=ROOT,
            env=env,
            capture_output=True,
        )
    assert len(list(out.glob("shard-*-of-00004.parquet"))) == tasks
    table = merged(walker_bin, out)
    pd.testing.assert_frame_equal(table, walker.sweep(SPEC, tmp_path / "local"))
    # Outside an array the script refuses to start, naming what is missing.
    bare = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}
    run = subprocess.run(
        ["bash", str(ROOT / "deploy/slurm/sweep.sbatch"), str(spec), str(out)],
        cwd=ROOT,
        env=bare,
        capture_output=True,
        text=True,
    )
    assert run.returncode != 0 and "SLURM_ARRAY_TASK_ID" in run.stderr


def test_the_kubernetes_indexed_job_command_writes_the_whole_table(tmp_path, walker_bin):
    docs = list(yaml.safe_load_all((ROOT / "deploy/kubernetes/sweep-job.yaml").read_text()))
    job = docs[0]["spec"]
    assert docs[0]["kind"] == "Job" and job["completionMode"] == "Indexed"
    pod = job["template"]["spec"]
    assert pod["restartPolicy"] == "Never"
    container = pod["containers"][0]
    command = container["command"] + container["args"]
    assert command[:2] == ["sh", "-c"]
    script = command[2]
    n = job["completions"]
    assert f'/{n}"' in script, "the shard count in --shard must equal completions"
    mounts = {m["name"]: m["mountPath"] for m in container["volumeMounts"]}
    spec, data = spec_file(tmp_path), tmp_path / "data"
    # What a pod sees at its mount points, here.
    # The spec is mounted as one file (`subPath`) among the image's assets.
    assert container["volumeMounts"][0]["subPath"] == "spec.toml"
    local = script.replace(mounts["spec"], str(spec)).replace(mounts["data"], str(data))
    assert local != script
    for index in range(n):
        env = {**os.environ, "JOB_COMPLETION_INDEX": str(index), "PATH": f"{pathlib.Path(walker_bin).resolve().parent}:{os.environ['PATH']}"}
        subprocess.run(["sh", "-c", local], check=True, cwd=ROOT, env=env, capture_output=True)
    out = data / "sweep"
    assert len(list(out.glob(f"shard-*-of-{n:05}.parquet"))) == n
    merge = list(yaml.safe_load_all((ROOT / "deploy/kubernetes/merge-job.yaml").read_text()))[0]
    merge_command = merge["spec"]["template"]["spec"]["containers"][0]["command"]
    assert merge_command == ["walker", "sweep", "--merge", "/data/sweep"]
    pd.testing.assert_frame_equal(merged(walker_bin, out), walker.sweep(SPEC, tmp_path / "local"))
