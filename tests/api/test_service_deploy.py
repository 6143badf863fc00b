"""The Dockerfile and the Kubernetes manifests agree with the service (port, probes, user)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[2]


def dockerfile() -> list[str]:
    text = (REPO / "Dockerfile").read_text("utf-8").replace("\\\n", " ")
    return [line.strip() for line in text.splitlines() if line.strip() and line[0] != "#"]


def test_dockerfile_shape() -> None:
    lines = dockerfile()
    froms = [line for line in lines if line.startswith("FROM ")]
    assert len(froms) >= 2 and froms[0].startswith("FROM python:3.11-slim")  # multi-stage
    assert froms[-1] == "FROM python:3.11-slim"
    copies = [i for i, line in enumerate(lines) if line.startswith("COPY ")]
    deps = next(i for i in copies if "requirements/docker.txt" in lines[i])
    code = next(i for i in copies if lines[i].startswith("COPY caplan"))
    assert deps < code  # dependencies in their own, earlier layer
    assert any(re.match(r"USER [1-9]\d*", line) for line in lines)  # not root
    assert any(line.startswith("HEALTHCHECK") and "/healthz" in line for line in lines)
    assert "EXPOSE 8000" in lines
    assert any("NUMBA_CACHE_DIR=" in line for line in lines)
    assert any("CAPLAN_WORKERS=" in line for line in lines)


def test_docker_constraints_pin_every_runtime_dependency() -> None:
    pins = {}
    for line in (REPO / "requirements" / "docker.txt").read_text("utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, version = line.partition("==")
            assert version, f"not pinned: {line}"
            pins[name.lower()] = version
    for dep in ("numpy", "scipy", "numba", "pydantic", "pydantic-settings", "fastapi", "uvicorn"):
        assert dep in pins


def manifests() -> dict[str, dict[str, Any]]:
    yaml = pytest.importorskip("yaml")
    docs = {}
    for path in sorted((REPO / "deploy" / "k8s").glob("*.yaml")):
        for doc in yaml.safe_load_all(path.read_text("utf-8")):
            docs[doc["kind"]] = doc
    return docs


def test_kubernetes_manifests_fit_together() -> None:
    docs = manifests()
    deployment, service, hpa = docs["Deployment"], docs["Service"], docs["HorizontalPodAutoscaler"]
    pod = deployment["spec"]["template"]
    (container,) = pod["spec"]["containers"]
    assert container["ports"][0]["containerPort"] == 8000
    for probe in ("livenessProbe", "readinessProbe", "startupProbe"):
        assert container[probe]["httpGet"]["path"] == "/healthz"
    assert container["resources"]["requests"]["cpu"]
    assert container["resources"]["requests"]["memory"]
    assert container["securityContext"]["readOnlyRootFilesystem"] is True
    mounts = {m["mountPath"] for m in container["volumeMounts"]}
    assert "/var/cache/caplan" in mounts  # where NUMBA_CACHE_DIR points
    labels = pod["metadata"]["labels"]
    assert service["spec"]["selector"].items() <= labels.items()
    assert hpa["spec"]["scaleTargetRef"]["name"] == deployment["metadata"]["name"]
    assert hpa["spec"]["minReplicas"] >= 2
