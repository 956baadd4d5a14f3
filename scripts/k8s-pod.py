#!/usr/bin/env python3
"""Runs a Kubernetes Job manifest's container on this machine as its pod would, without a cluster.

What the kubelet and the Job controller would do, and no more: the container's `command` and
`args` unchanged (with `$(VAR)` expanded from the container's `env`, as Kubernetes does), its
`env`, `JOB_COMPLETION_INDEX` for an Indexed Job, and each volume mounted at its `mountPath`
as a folder of this machine given by `--volume NAME=DIR` (paths in the arguments under a
`mountPath` are rewritten to that folder). The image is this machine: its first command word is
looked up on PATH, which `--path DIR` extends. scripts/test-cluster.sh runs the examples'
manifests this way (docs/cluster.md); PyYAML comes with kubernetes-validate in its venv.

  k8s-pod.py describe JOB.yaml                      # prints: completions parallelism
  k8s-pod.py check SWEEP_JOB.yaml MERGE_JOB.yaml PVC.yaml
  k8s-pod.py run JOB.yaml --volume NAME=DIR... [--path DIR] [--index K] [--completions N]

`--completions N` runs the Indexed Job as if its `completions` were N: the manifest's command
must pass `--shards` equal to its `completions`, and both become N (what editing the two
numbers in the manifest would do). Exit status: the container's, or 2 for a manifest this
cannot run.
"""

import argparse
import os
import re
import sys

import yaml


class ManifestError(Exception):
    """A manifest this script refuses, with the reason."""


def load(path):
    with open(path, encoding="utf-8") as f:
        docs = [d for d in yaml.safe_load_all(f) if d is not None]
    if len(docs) != 1:
        raise ManifestError(f"{path}: expected one resource, found {len(docs)}")
    return docs[0]


def job_parts(path):
    """The Job, its pod spec and its one container."""
    job = load(path)
    if job.get("kind") != "Job" or job.get("apiVersion") != "batch/v1":
        raise ManifestError(f"{path}: not a batch/v1 Job")
    pod = job["spec"]["template"]["spec"]
    containers = pod.get("containers", [])
    if len(containers) != 1 or pod.get("initContainers"):
        raise ManifestError(f"{path}: expected exactly one container and no init containers")
    return job, pod, containers[0]


def indexed(job):
    return job["spec"].get("completionMode") == "Indexed"


def expand(word, env):
    """Kubernetes' `$(VAR)` expansion in command and args; `$$` is a literal `$`."""

    def one(m):
        if m.group(0) == "$$":
            return "$"
        name = m.group(1)
        return env[name] if name in env else m.group(0)

    return re.sub(r"\$\$|\$\(([A-Za-z_][A-Za-z0-9_]*)\)", one, word)


def container_env(container, path):
    env = {}
    for var in container.get("env", []):
        if "value" not in var:
            raise ManifestError(f"{path}: env {var.get('name')} has no plain value")
        env[var["name"]] = str(var["value"])
    return env


def argv(container, env):
    words = [str(w) for w in container.get("command", [])]
    words += [str(w) for w in container.get("args", [])]
    if not words:
        raise ManifestError("the container has no command (the image's would run)")
    return [expand(w, env) for w in words]


def shards_argument(words, path):
    """The index of the value of `--shards` in the command line."""
    positions = [i + 1 for i, w in enumerate(words) if w == "--shards"]
    if len(positions) != 1 or positions[0] >= len(words):
        raise ManifestError(f"{path}: the command passes --shards N not exactly once")
    return positions[0]


def mounts(container):
    """The container's mounts, longest path first (the innermost mount wins)."""
    out = [(m["mountPath"].rstrip("/") or "/", m["name"]) for m in container.get("volumeMounts", [])]
    return sorted(out, key=lambda m: len(m[0]), reverse=True)


def under(word, mount_path):
    return word == mount_path or word.startswith(mount_path + "/")


def rewrite(words, container, volumes, path):
    """Arguments under a mount rewritten to its folder; any other absolute path is refused."""
    out = []
    for word in words[1:]:
        for mount_path, name in mounts(container):
            if under(word, mount_path):
                if name not in volumes:
                    raise ManifestError(f"{path}: no --volume {name}=DIR for {mount_path}")
                word = volumes[name] + word[len(mount_path):]
                break
        else:
            if word.startswith("/"):
                raise ManifestError(f"{path}: {word} is in the image, not on a volume")
        out.append(word)
    return [words[0]] + out


def describe(args):
    job, _, _ = job_parts(args.manifest)
    spec = job["spec"]
    print(spec.get("completions", 1), spec.get("parallelism", 1))
    return 0


def check(args):
    """What a real run of the two Jobs relies on, and the manifests cannot say themselves."""
    sweep, sweep_pod, sweep_c = job_parts(args.sweep)
    merge, merge_pod, merge_c = job_parts(args.merge)
    pvc = load(args.pvc)
    problems = []
    if not indexed(sweep):
        problems.append(f"{args.sweep}: completionMode is not Indexed")
    words = argv(sweep_c, container_env(sweep_c, args.sweep))
    at = shards_argument(words, args.sweep)
    if words[at] != str(sweep["spec"].get("completions")):
        problems.append(
            f"{args.sweep}: --shards {words[at]} but completions {sweep['spec'].get('completions')}"
        )
    for path, pod in [(args.sweep, sweep_pod), (args.merge, merge_pod)]:
        if pod.get("restartPolicy") != "Never":
            problems.append(f"{path}: restartPolicy is not Never (a retry is a new pod)")
    if pvc.get("kind") != "PersistentVolumeClaim":
        problems.append(f"{args.pvc}: not a PersistentVolumeClaim")
    elif "ReadWriteMany" not in pvc["spec"].get("accessModes", []):
        problems.append(f"{args.pvc}: not ReadWriteMany (shard pods run on many nodes)")

    def claim_mount(pod, container):
        claims = {
            v["name"]: v["persistentVolumeClaim"]["claimName"]
            for v in pod.get("volumes", [])
            if "persistentVolumeClaim" in v
        }
        return {
            mount_path: claims[name] for mount_path, name in mounts(container) if name in claims
        }

    sweep_mounts = claim_mount(sweep_pod, sweep_c)
    merge_mounts = claim_mount(merge_pod, merge_c)
    name = pvc.get("metadata", {}).get("name")
    for path, found in [(args.sweep, sweep_mounts), (args.merge, merge_mounts)]:
        if list(found.values()) != [name]:
            problems.append(f"{path}: mounts claims {sorted(found.values())}, not [{name}]")
    out_dir = words[words.index("--out") + 1] if "--out" in words else None
    merge_words = argv(merge_c, container_env(merge_c, args.merge))
    if merge_words[1:3] != ["sweep", "merge"] or len(merge_words) < 4:
        problems.append(f"{args.merge}: the command is not `grasplab sweep merge DIR ...`")
    elif merge_words[3] != out_dir:
        problems.append(f"{args.merge}: merges {merge_words[3]}, the shards go to {out_dir}")
    elif sorted(sweep_mounts) != sorted(merge_mounts):
        problems.append("the two Jobs mount the claim at different paths")
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


def run(args):
    job, _, container = job_parts(args.manifest)
    env = container_env(container, args.manifest)
    words = argv(container, env)
    completions = int(job["spec"].get("completions", 1))
    if args.completions is not None:
        at = shards_argument(words, args.manifest)
        if words[at] != str(completions):
            raise ManifestError(f"{args.manifest}: --shards {words[at]} but completions {completions}")
        completions = args.completions
        words[at] = str(completions)
    volumes = {}
    for spec in args.volume:
        name, sep, folder = spec.partition("=")
        if not sep or not os.path.isdir(folder):
            raise ManifestError(f"--volume {spec}: expected NAME=an existing folder")
        volumes[name] = os.path.abspath(folder)
    words = rewrite(words, container, volumes, args.manifest)
    child_env = dict(os.environ)
    child_env.update(env)
    if args.path:
        child_env["PATH"] = os.path.abspath(args.path) + os.pathsep + child_env.get("PATH", "")
    if indexed(job):
        if args.index is None or not 0 <= args.index < completions:
            raise ManifestError(f"an Indexed Job needs --index K with 0 <= K < {completions}")
        child_env["JOB_COMPLETION_INDEX"] = str(args.index)
    elif args.index is not None:
        raise ManifestError(f"{args.manifest} is not an Indexed Job: no --index")
    sys.stdout.flush()
    os.execvpe(words[0], words, child_env)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    sub = parser.add_subparsers(dest="action", required=True)
    d = sub.add_parser("describe")
    d.add_argument("manifest")
    c = sub.add_parser("check")
    c.add_argument("sweep")
    c.add_argument("merge")
    c.add_argument("pvc")
    r = sub.add_parser("run")
    r.add_argument("manifest")
    r.add_argument("--volume", action="append", default=[])
    r.add_argument("--path")
    r.add_argument("--index", type=int)
    r.add_argument("--completions", type=int)
    args = parser.parse_args()
    try:
        return {"describe": describe, "check": check, "run": run}[args.action](args)
    except (ManifestError, KeyError, TypeError, OSError) as e:
        print(f"k8s-pod: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
