#!/usr/bin/env python3
"""Static checks of the deployment files, for a CI without a Docker daemon or a cluster.

- The Dockerfile builds with the command docs/deploy.md documents, copies what the image needs,
  and its ENTRYPOINT and CMD name a real subcommand and real flags.
- docker-compose.yml and every manifest of deploy/k8s parse as YAML; every flapsweep command in
  them (compose `command`, container `args`) names an existing subcommand and existing flags,
  and every FLAPSWEEP_* variable they set is one the binary reads.
- The Slurm script's flapsweep command does the same.

Usage: .ci/check-deploy.py target/release/flapsweep
"""

import re
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
BUILD = "cargo build --release --locked --bin flapsweep"
problems = []


def helps(binary):
    """Each subcommand's --help text, by name."""
    top = subprocess.run([binary, "--help"], capture_output=True, text=True, check=True).stdout
    names = re.findall(r"^  ([a-z]+)\s", top.split("Commands:")[1].split("Options:")[0], re.M)
    return {
        name: subprocess.run([binary, name, "--help"], capture_output=True, text=True, check=True).stdout
        for name in names
        if name != "help"
    }


def variables(texts):
    """The FLAPSWEEP_* variables the binary reads: those its help lists, and the token (read from
    the environment only, so that it never shows in `ps`) that docs/api.md documents."""
    found = set(re.findall(r"\[env: (FLAPSWEEP_[A-Z_]+)=", "\n".join(texts)))
    api = (ROOT / "docs/api.md").read_text()
    if "FLAPSWEEP_API_TOKEN" in api:
        found.add("FLAPSWEEP_API_TOKEN")
    return found


def check_command(where, words, help_of):
    """A flapsweep command line: its subcommand exists and each --flag is in its help."""
    if not words:
        return
    sub, flags = words[0], [w.split("=")[0] for w in words[1:] if w.startswith("--")]
    if sub not in help_of:
        problems.append(f"{where}: '{sub}' is not a flapsweep subcommand ({', '.join(help_of)})")
        return
    for flag in flags:
        if not re.search(rf"(^|[\s,]){re.escape(flag)}[\s=<]", help_of[sub], re.M):
            problems.append(f"{where}: flapsweep {sub} has no flag {flag}")


def check_env(where, names, known):
    for name in names:
        if name.startswith("FLAPSWEEP_") and name not in known:
            problems.append(f"{where}: {name} is not a variable flapsweep reads")


def check_dockerfile(help_of):
    text = (ROOT / "Dockerfile").read_text()
    runs = re.findall(r"^RUN (.+)$", text, re.M)
    if BUILD not in runs:
        problems.append(f"Dockerfile: no 'RUN {BUILD}'")
    if BUILD not in (ROOT / "docs/deploy.md").read_text():
        problems.append(f"docs/deploy.md does not document '{BUILD}'")
    copied = {w for line in re.findall(r"^COPY (?!--from)(.+)$", text, re.M) for w in line.split()[:-1]}
    for needed in ["Cargo.toml", "Cargo.lock", "src", "migrations", "configs", "web"]:
        if needed not in copied:
            problems.append(f"Dockerfile: does not copy {needed}")
    if "COPY --from=build /src/target/release/flapsweep /usr/local/bin/flapsweep" not in text:
        problems.append("Dockerfile: the runtime stage does not take the built binary")
    entry = re.search(r'^ENTRYPOINT \["flapsweep"\]$', text, re.M)
    cmd = re.search(r"^CMD (\[.*\])$", text, re.M)
    if not entry or not cmd:
        problems.append("Dockerfile: ENTRYPOINT [\"flapsweep\"] with a CMD expected")
    else:
        check_command("Dockerfile CMD", yaml.safe_load(cmd.group(1)), help_of)


def check_compose(help_of, known):
    doc = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
    for name, service in doc["services"].items():
        where = f"docker-compose.yml services.{name}"
        if service.get("image", "").startswith("flapsweep"):
            check_command(where, service.get("command", []), help_of)
        check_env(where, service.get("environment", {}), known)


def containers(doc):
    spec = (doc.get("spec") or {}).get("template", {}).get("spec", {})
    return spec.get("containers", [])


def check_k8s(help_of, known):
    files = sorted((ROOT / "deploy/k8s").glob("*.yaml"))
    if not files:
        problems.append("deploy/k8s: no manifests")
    for path in files:
        for doc in yaml.safe_load_all(path.read_text()):
            if not doc or "kind" not in doc or "apiVersion" not in doc:
                problems.append(f"{path.name}: a document without kind and apiVersion")
                continue
            for c in containers(doc):
                where = f"{path.name} {doc['kind']}/{doc['metadata']['name']}"
                if c["image"].startswith("flapsweep"):
                    check_command(where, c.get("args", []), help_of)
                check_env(where, [e["name"] for e in c.get("env", [])], known)


def check_slurm(help_of, known):
    for path in sorted((ROOT / "deploy/slurm").glob("*.sbatch")):
        text = path.read_text()
        lines = [l for l in text.splitlines() if re.match(r"^\s*(exec\s+)?flapsweep\s", l)]
        if not lines:
            problems.append(f"{path.name}: no flapsweep command")
        for line in lines:
            words = re.sub(r"^\s*(exec\s+)?flapsweep\s+", "", line).split()
            check_command(path.name, words, help_of)
        check_env(path.name, re.findall(r"\b(FLAPSWEEP_[A-Z_]+)\b", text), known)


def main():
    help_of = helps(sys.argv[1])
    known = variables(help_of.values())
    check_dockerfile(help_of)
    check_compose(help_of, known)
    check_k8s(help_of, known)
    check_slurm(help_of, known)
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        sys.exit(1)
    print(f"deployment files agree with the binary ({', '.join(sorted(help_of))})")


if __name__ == "__main__":
    main()
