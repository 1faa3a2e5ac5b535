#!/usr/bin/env python3
"""Checks the Kubernetes manifests without a cluster.

    python3 scripts/k8s/check.py [RENDER_JOB.yaml MERGE_JOB.yaml]

Every resource is validated (strict: no unknown fields) against the API schemas that
the kubernetes-validate package bundles (`pip install kubernetes-validate`; it works
offline), for the oldest and the newest Kubernetes it knows, and the two jobs are
checked against each other and against snell's farm interface: an Indexed render Job
whose `completions` equals its `--parts N`, pods that run `render ... --part auto
--parts N -o /out/part-{part}.exr --resume`, and both jobs on the one claim, at /out,
with the same image. Prints one line per problem and exits 1 if there is any.
"""

import sys
from pathlib import Path

import kubernetes_validate
import yaml

HERE = Path(__file__).resolve().parent
VERSIONS = ("1.25.0", kubernetes_validate.utils.latest_version())


def load(path):
    with open(path, encoding="utf-8") as f:
        return [doc for doc in yaml.safe_load_all(f) if doc is not None]


def schema_problems(path, docs):
    problems = []
    for doc in docs:
        name = f"{doc.get('kind')}/{doc.get('metadata', {}).get('name')}"
        for version in VERSIONS:
            try:
                kubernetes_validate.validate(doc, version, strict=True)
            except kubernetes_validate.ValidationError as e:
                where = ".".join(str(p) for p in e.path) or "(top)"
                problems.append(f"{path}: {name}, Kubernetes {version}: {where}: {e.message}")
    return problems


def only(docs, kind, path):
    found = [d for d in docs if d.get("kind") == kind]
    if len(found) != 1:
        raise SystemExit(f"{path}: expected one {kind}, found {len(found)}")
    return found[0]


def pod(job):
    spec = job["spec"]["template"]["spec"]
    return spec, spec["containers"][0]


def claims(pod_spec):
    """(claim names of the pod's volumes, mount paths of those volumes)."""
    volumes = {v["name"]: v["persistentVolumeClaim"]["claimName"]
               for v in pod_spec.get("volumes", []) if "persistentVolumeClaim" in v}
    mounts = {m["mountPath"] for c in pod_spec["containers"]
              for m in c.get("volumeMounts", []) if m["name"] in volumes}
    return set(volumes.values()), mounts


def flag(args, name, path):
    if name not in args or args.index(name) + 1 >= len(args):
        raise SystemExit(f"{path}: the render args lack `{name} VALUE`")
    return args[args.index(name) + 1]


def render_problems(path, job, claim):
    spec, container = pod(job)
    args = container.get("args", [])
    parts = flag(args, "--parts", path)
    expect = [
        (job["spec"].get("completionMode") == "Indexed", "completionMode is not Indexed"),
        (args[:1] == ["render"], "the container's args do not start with `render`"),
        (flag(args, "--part", path) == "auto", "`--part` is not `auto`"),
        (parts == str(job["spec"].get("completions")),
         f"completions ({job['spec'].get('completions')}) differs from --parts ({parts})"),
        (1 <= job["spec"].get("parallelism", 1) <= job["spec"].get("completions", 1),
         "parallelism is not between 1 and completions"),
        (flag(args, "-o", path) == "/out/part-{part}.exr", "`-o` is not /out/part-{part}.exr"),
        ("--resume" in args, "the render does not --resume"),
        (claims(spec) == ({claim}, {"/out"}), f"the pod does not mount the claim {claim} at /out"),
    ]
    return [f"{path}: job {job['metadata']['name']}: {why}" for ok, why in expect if not ok]


def merge_problems(path, job, claim, image):
    spec, container = pod(job)
    script = " ".join(container.get("command", []) + container.get("args", []))
    expect = [
        (job["spec"].get("completionMode", "NonIndexed") == "NonIndexed", "the merge job is indexed"),
        ("snell merge" in script and "/out/part-" in script, "the pod does not run `snell merge /out/part-...`"),
        (container.get("image") == image, f"its image is not the render job's ({image})"),
        (claims(spec) == ({claim}, {"/out"}), f"the pod does not mount the claim {claim} at /out"),
    ]
    return [f"{path}: job {job['metadata']['name']}: {why}" for ok, why in expect if not ok]


def main(argv):
    render_path, merge_path = argv or (HERE / "render-job.yaml", HERE / "merge-job.yaml")
    render_docs, merge_docs = load(render_path), load(merge_path)
    problems = schema_problems(render_path, render_docs) + schema_problems(merge_path, merge_docs)
    if not problems:
        claim = only(render_docs, "PersistentVolumeClaim", render_path)["metadata"]["name"]
        render = only(render_docs, "Job", render_path)
        problems += render_problems(render_path, render, claim)
        image = pod(render)[1].get("image")
        problems += merge_problems(merge_path, only(merge_docs, "Job", merge_path), claim, image)
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        return 1
    print(f"k8s manifests: {render_path} and {merge_path} valid for Kubernetes {' and '.join(VERSIONS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
