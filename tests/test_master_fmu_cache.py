"""The on-disk extraction cache (orchestration/master/fmu_cache.py): an entry per FMU
content, made atomically, checked on every use, one live instance per entry and process,
safe for processes that make the same entry at once, and a switch that turns it off."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

from orchestration.api import ScenarioRunner, simulate
from orchestration.master import fmu_cache
from orchestration.master.model_description import sha256_of

pytestmark = pytest.mark.integration

SCENARIO = {
    "name": "cache", "stop_time": 0.2,
    "controller": {"algorithm": "asmc"},
    "plant": {"parameter_set": "paper"},
    "trajectory": {"type": "sine", "offset": 0.03, "amplitude": 0.01, "frequency": 1.0},
}
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty cache of this test's own."""
    root = tmp_path / "fmu-cache"
    monkeypatch.setenv(fmu_cache.CACHE_VARIABLE, str(root))
    return root


def scenario(plant: Path, controller: Path) -> dict:
    return {**SCENARIO, "fmus": {"plant": str(plant), "controller": str(controller)}}


def entries(root: Path) -> list[Path]:
    return sorted(p for p in root.iterdir()) if root.is_dir() else []


def loaded_files(fmu: Path) -> dict[str, bytes]:
    """What the runner loads from the archive: its members as extract_for_loading picks
    them (the model description, the linux64 binary, resources)."""
    with zipfile.ZipFile(fmu) as archive:
        return {n: archive.read(n) for n in archive.namelist()
                if n.startswith(("modelDescription.xml", "binaries/linux64/", "resources/"))
                and not n.endswith("/")}


def folder_files(folder: Path) -> dict[str, bytes]:
    return {str(f.relative_to(folder)): f.read_bytes()
            for f in folder.rglob("*") if f.is_file()}


def test_runs_load_from_one_entry_per_fmu_with_the_results_of_no_cache(
        cache: Path, monkeypatch: pytest.MonkeyPatch, native_plant_fmu_path: Path,
        native_controller_fmu_path: Path) -> None:
    run = scenario(native_plant_fmu_path, native_controller_fmu_path)
    first, second = simulate(run), simulate(run)
    made = entries(cache)
    assert [p.name for p in made] == sorted(
        f"{sha256_of(p)}-linux64-{fmu_cache.LAYOUT}"
        for p in (native_plant_fmu_path, native_controller_fmu_path))
    for entry, fmu in zip(made, sorted((native_plant_fmu_path, native_controller_fmu_path),
                                       key=sha256_of), strict=True):
        assert folder_files(entry / "fmu") == loaded_files(fmu)
    monkeypatch.setenv(fmu_cache.CACHE_VARIABLE, "off")
    assert fmu_cache.lease(native_plant_fmu_path, sha256_of(native_plant_fmu_path)) is None
    uncached = simulate(run)
    assert first.frame.equals(uncached.frame) and second.frame.equals(uncached.frame)
    assert first.metrics == uncached.metrics


def test_a_changed_fmu_gets_an_entry_of_its_own(
        cache: Path, tmp_path: Path, native_plant_fmu_path: Path,
        native_controller_fmu_path: Path) -> None:
    plant = tmp_path / "plant.fmu"
    plant.write_bytes(native_plant_fmu_path.read_bytes())
    run = scenario(plant, native_controller_fmu_path)
    before = simulate(run)
    old = set(entries(cache))
    # the same path, other content: a description the model description now carries
    with zipfile.ZipFile(native_plant_fmu_path) as src, \
            zipfile.ZipFile(plant, "w", zipfile.ZIP_DEFLATED) as dest:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'description="', b'description="changed: ', 1)
            dest.writestr(item, data)
    os.utime(plant, ns=(plant.stat().st_atime_ns, plant.stat().st_mtime_ns + 10**9))
    after = simulate(run)
    new = set(entries(cache)) - old
    assert len(new) == 1 and old <= set(entries(cache))
    entry = new.pop()
    assert entry.name.startswith(hashlib.sha256(plant.read_bytes()).hexdigest())
    assert (entry / "fmu/modelDescription.xml").read_bytes() == \
        loaded_files(plant)["modelDescription.xml"]
    assert b"changed: " in (entry / "fmu/modelDescription.xml").read_bytes()
    assert after.frame.equals(before.frame)


@pytest.mark.parametrize("damage", ["binary", "truncated", "manifest", "missing"])
def test_a_corrupted_entry_is_extracted_again(
        cache: Path, damage: str, native_plant_fmu_path: Path,
        native_controller_fmu_path: Path) -> None:
    sha = sha256_of(native_plant_fmu_path)
    leased = fmu_cache.lease(native_plant_fmu_path, sha)
    assert leased is not None
    leased.release()
    folder = Path(leased.folder)
    binary = folder / "binaries/linux64/EhssPlantNative.so"
    if damage == "binary":  # same size, one byte changed
        data = bytearray(binary.read_bytes())
        data[len(data) // 2] ^= 0xFF
        binary.write_bytes(bytes(data))
    elif damage == "truncated":
        binary.write_bytes(binary.read_bytes()[:1000])
    elif damage == "manifest":
        (folder.parent / fmu_cache.MANIFEST).write_text("{")
    else:
        binary.unlink()
    again = fmu_cache.lease(native_plant_fmu_path, sha)
    assert again is not None and again.folder == leased.folder
    again.release()
    assert folder_files(folder) == loaded_files(native_plant_fmu_path)
    assert [p.name for p in entries(cache)] == [folder.parent.name]  # nothing left aside
    result = simulate(scenario(native_plant_fmu_path, native_controller_fmu_path))
    assert result.ok, result.message


def test_a_second_live_runner_of_the_same_fmu_loads_a_private_copy(
        cache: Path, native_plant_fmu_path: Path, native_controller_fmu_path: Path) -> None:
    run = scenario(native_plant_fmu_path, native_controller_fmu_path)
    with ScenarioRunner() as one, ScenarioRunner() as two:
        a, b = simulate(run, runner=one), simulate(run, runner=two)
        dirs = [{n: Path(i.unzip_dir) for n, i in r.instances.items()}
                for r in (*one._runners.values(), *two._runners.values())]
        assert all(cache in d.parents for d in dirs[0].values())
        assert not any(cache in d.parents for d in dirs[1].values())
        private = {d.parent for d in dirs[1].values()}
    assert not any(p.exists() for p in private)  # removed on close
    assert a.frame.equals(b.frame)
    sha = sha256_of(native_plant_fmu_path)
    leased = fmu_cache.lease(native_plant_fmu_path, sha)  # free again after close
    assert leased is not None
    leased.release()


CHILD = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from orchestration.master import fmu_cache
    fmu, sha, go = Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
    while not go.exists():
        time.sleep(0.001)
    leased = fmu_cache.lease(fmu, sha)
    print(leased.folder if leased else "none", flush=True)
""")


def test_processes_that_make_one_entry_at_once_share_it(
        cache: Path, tmp_path: Path, native_plant_fmu_path: Path) -> None:
    sha = sha256_of(native_plant_fmu_path)
    go = tmp_path / "go"
    env = {**os.environ, fmu_cache.CACHE_VARIABLE: str(cache),
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    children = [subprocess.Popen([sys.executable, "-c", CHILD, str(native_plant_fmu_path),
                                  sha, str(go)], stdout=subprocess.PIPE, text=True, env=env)
                for _ in range(4)]
    go.touch()
    folders = {child.communicate(timeout=120)[0].strip() for child in children}
    assert all(child.returncode == 0 for child in children)
    entry = cache / f"{sha}-linux64-{fmu_cache.LAYOUT}"
    assert folders == {str(entry / "fmu")}
    assert entries(cache) == [entry]  # one entry, no temporaries left
    assert folder_files(entry / "fmu") == loaded_files(native_plant_fmu_path)


def test_clear_empties_the_cache(cache: Path, native_plant_fmu_path: Path) -> None:
    leased = fmu_cache.lease(native_plant_fmu_path, sha256_of(native_plant_fmu_path))
    assert leased is not None
    assert fmu_cache.clear() == 0 and len(entries(cache)) == 1  # leased: kept
    leased.release()
    assert fmu_cache.clear() == 1 and entries(cache) == []
