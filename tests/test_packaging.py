"""Packaging contract of the three SAQ packages (see README "Layout").

These check the *installed* result in the running interpreter's prefix (the .venv
set up by scripts/setup_env.sh), so they fail when an install is missing or stale.
"""
import ast
import json
import configparser
import importlib.metadata as md
import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SRC = REPO_ROOT / 'src'
PREFIX = Path(sys.prefix)

# package -> {lib/<pkg> executable: (module, function)}
LIB_EXES = {
    'saq_plant': {'plant': ('saq_plant.launch', 'plant')},
    'saq_controller': {'controller': ('saq_controller.launch', 'controller')},
    'saq_sweep': {'sweep': ('saq_sweep.launch', 'sweep'),
                  'road': ('saq_sweep.launch', 'road'),
                  'replay': ('saq_sweep.launch', 'replay'),
                  'live': ('saq_sweep.launch', 'live')},
}
# package -> {console script: 'module:function'}
CONSOLE_SCRIPTS = {
    'saq_plant': {'plant': 'saq_plant.launch:plant'},
    'saq_controller': {'controller': 'saq_controller.launch:controller'},
    'saq_sweep': {'sweep': 'saq_sweep.launch:sweep',
                  'road': 'saq_sweep.launch:road',
                  'replay': 'saq_sweep.launch:replay',
                  'live': 'saq_sweep.launch:live',
                  'saq': 'saq_sweep.launch:saq'},
}
COMMON_EXEC_DEPENDS = {'rclpy', 'std_msgs', 'sensor_msgs', 'rosgraph_msgs',
                       'builtin_interfaces'}
PACKAGES = sorted(LIB_EXES)


def _is_exe(path: Path) -> bool:
    return path.is_file() and os.access(path, os.X_OK)


def _package_xml(pkg: str) -> ET.Element:
    return ET.parse(SRC / pkg / 'package.xml').getroot()


def _setup_py_version(pkg: str) -> str:
    tree = ast.parse((SRC / pkg / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup':
            for kw in node.keywords:
                if kw.arg == 'version':
                    return ast.literal_eval(kw.value)
    raise AssertionError(f'{pkg}/setup.py: no literal version= in setup()')


@pytest.mark.parametrize('pkg', PACKAGES)
def test_package_xml(pkg):
    root = _package_xml(pkg)
    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert root.findtext('name') == pkg
    assert root.findtext('export/build_type') == 'ament_python'
    assert root.findtext('version') == _setup_py_version(pkg)
    deps = {e.text for e in root.findall('exec_depend')}
    assert COMMON_EXEC_DEPENDS <= deps, COMMON_EXEC_DEPENDS - deps
    if pkg == 'saq_sweep':
        assert {'saq_plant', 'saq_controller'} <= deps


@pytest.mark.parametrize('pkg', PACKAGES)
def test_source_layout(pkg):
    base = SRC / pkg
    assert (base / 'resource' / pkg).is_file()
    assert (base / pkg / '__init__.py').is_file()
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read(base / 'setup.cfg')
    assert cfg['develop']['script_dir'] == f'$base/lib/{pkg}'
    assert cfg['install']['install_scripts'] == f'$base/lib/{pkg}'
    for exe in LIB_EXES[pkg]:
        # must be executable in the tree, so git records mode 100755
        assert _is_exe(base / 'lib_scripts' / exe), exe


@pytest.mark.parametrize('pkg', PACKAGES)
def test_installed_ament_files(pkg):
    marker = PREFIX / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg
    assert marker.is_file(), f'{marker} missing: run scripts/setup_env.sh'
    installed_xml = PREFIX / 'share' / pkg / 'package.xml'
    assert installed_xml.is_file()
    assert installed_xml.read_bytes() == (SRC / pkg / 'package.xml').read_bytes(), \
        'installed package.xml is stale: rerun scripts/setup_env.sh'
    assert md.version(pkg) == _setup_py_version(pkg)


@pytest.mark.parametrize('pkg', PACKAGES)
def test_installed_lib_executables(pkg):
    for exe in LIB_EXES[pkg]:
        path = PREFIX / 'lib' / pkg / exe
        assert _is_exe(path), f'{path} missing or not executable'


@pytest.mark.parametrize('pkg', PACKAGES)
def test_console_scripts(pkg):
    eps = {ep.name: ep.value
           for ep in md.distribution(pkg).entry_points if ep.group == 'console_scripts'}
    assert eps == CONSOLE_SCRIPTS[pkg]
    for name in eps:
        assert _is_exe(PREFIX / 'bin' / name), name


@pytest.mark.parametrize('pkg,exe', [(p, e) for p in PACKAGES for e in LIB_EXES[p]])
def test_lib_executable_runs_entry_in_prefix_interpreter(pkg, exe, tmp_path):
    """The lib/<pkg>/<exe> launcher must use <prefix>/bin/python3, call module:main
    with argv intact and pass its return value on as exit status.

    A stand-in module on PYTHONPATH shadows the real one (only in the subprocess).
    """
    module, func = LIB_EXES[pkg][exe]
    fake = tmp_path / Path(*module.split('.')).with_suffix('.py')
    fake.parent.mkdir(parents=True, exist_ok=True)
    (fake.parent / '__init__.py').write_text('')
    fake.write_text(textwrap.dedent(f'''
        import json, sys
        def {func}():
            print(json.dumps({{'prefix': sys.prefix, 'argv': sys.argv}}))
            return 7
    '''))
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    path = PREFIX / 'lib' / pkg / exe
    proc = subprocess.run([str(path), '--ros-args', '-p', 'x:=1', 'a b'],
                          cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 7, proc.stderr

    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert os.path.realpath(out['prefix']) == os.path.realpath(sys.prefix)
    assert out['argv'] == [str(path), '--ros-args', '-p', 'x:=1', 'a b']


@pytest.mark.parametrize("choice", ["shm", "udp"])
def test_dds_profile_is_loopback_only(choice: str) -> None:
    """Each shipped profile: no builtin transports; every UDP transport and every
    initial peer on 127.0.0.1 only; no other network transport (TCP) at all; shared
    memory (which never leaves the host) the only other kind allowed."""
    from saq_sweep.dds import PROFILES

    ns = {'d': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    root = ET.parse(REPO_ROOT / 'config' / 'dds' / PROFILES[choice]).getroot()
    descriptors = root.findall('.//d:transport_descriptor', ns)
    kinds = {d.findtext('d:transport_id', namespaces=ns).strip(): d.findtext('d:type', namespaces=ns).strip()
             for d in descriptors}
    assert set(kinds.values()) <= {'UDPv4', 'SHM'}, kinds
    assert 'UDPv4' in kinds.values()  # discovery
    assert ('SHM' in kinds.values()) == (choice == 'shm')
    for desc in descriptors:
        if desc.findtext('d:type', namespaces=ns).strip() == 'UDPv4':
            addrs = [a.text.strip() for a in desc.findall('d:interfaceWhiteList/d:address', ns)]
            assert addrs == ['127.0.0.1'], addrs
    participants = root.findall('d:participant', ns)
    assert any(p.get('is_default_profile') == 'true' for p in participants)
    for p in participants:
        assert p.findtext('d:rtps/d:useBuiltinTransports', namespaces=ns).strip() == 'false'
        ids = {t.text.strip() for t in p.findall('d:rtps/d:userTransports/d:transport_id', ns)}
        assert ids and ids <= set(kinds)
        peers = [a.text.strip() for a in p.findall('.//d:initialPeersList//d:address', ns)]
        assert all(a == '127.0.0.1' for a in peers), peers


def test_tests_run_with_a_shipped_profile() -> None:
    """Whatever the tests run with is one of SAQ's loopback-only profiles (the default
    one unless ``SAQ_DDS=udp`` chose the UDP-only one)."""
    from saq_sweep.dds import PROFILES

    used = Path(os.environ['FASTRTPS_DEFAULT_PROFILES_FILE']).resolve().read_bytes()
    assert used in {(REPO_ROOT / 'config' / 'dds' / f).read_bytes() for f in PROFILES.values()}


@pytest.mark.parametrize("choice", ["shm", "udp"])
def test_packaged_dds_profile_is_the_project_profile(choice: str) -> None:
    """The in-process graph's profiles (shipped in saq_sweep) are config/dds/'s."""
    from saq_sweep.dds import PROFILES, profile_path

    assert profile_path(choice).read_bytes() == (REPO_ROOT / 'config' / 'dds' / PROFILES[choice]).read_bytes()


def test_default_profile_and_bad_choice(monkeypatch: pytest.MonkeyPatch) -> None:
    """The graph's default is shared memory; a profile the caller set is kept; an
    unknown choice names itself."""
    from saq_sweep.dds import ensure_loopback_dds, profile_path

    env: dict[str, str] = {}
    ensure_loopback_dds(env)
    assert Path(env['FASTRTPS_DEFAULT_PROFILES_FILE']).name == 'shm_loopback.xml'
    env = {'FASTRTPS_DEFAULT_PROFILES_FILE': '/x/mine.xml'}
    ensure_loopback_dds(env)
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == '/x/mine.xml'
    with pytest.raises(ValueError, match="'tcp' is not one of shm, udp"):
        profile_path('tcp')


@pytest.mark.parametrize(
    "pkg, exe, bad",
    [("saq_plant", "plant", "preset:=moon"), ("saq_controller", "controller", "law:=type9")],
)
def test_ros2_run_resolution_and_real_launch(pkg: str, exe: str, bad: str) -> None:
    """What ``ros2 run PKG EXE`` does: find PKG's prefix in the ament index (AMENT_PREFIX_PATH
    = the venv) and start ``lib/PKG/EXE``; a bad parameter stops it with one line."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix)
    prefix = subprocess.run(
        [sys.executable, "-c", f"from ament_index_python.packages import get_package_prefix as g; print(g('{pkg}'))"],
        capture_output=True, text=True, env=env, timeout=60, check=True,
    ).stdout.strip()
    assert Path(prefix).resolve() == Path(sys.prefix).resolve()
    launcher = Path(prefix) / "lib" / pkg / exe
    assert os.access(launcher, os.X_OK)
    proc = subprocess.run([str(launcher), "--ros-args", "-p", bad], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2, proc.stderr[-1500:]
    errors = [ln for ln in proc.stderr.splitlines() if "error" in ln.lower()]
    assert len(errors) == 1 and "Traceback" not in proc.stderr


@pytest.mark.parametrize("choice, profile", [("", "shm_loopback.xml"), ("shm", "shm_loopback.xml"),
                                             ("udp", "loopback.xml")])
def test_ros_env_profile_choice(choice: str, profile: str) -> None:
    """scripts/ros_env.sh: SAQ_DDS picks the profile (shared memory when unset)."""
    env = {k: v for k, v in os.environ.items() if k != 'SAQ_DDS'}
    if choice:
        env['SAQ_DDS'] = choice
    proc = subprocess.run(['bash', '-c', f'ROOT={REPO_ROOT}; source scripts/ros_env.sh; echo $FASTRTPS_DEFAULT_PROFILES_FILE'],
                          cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=30, check=True)
    assert Path(proc.stdout.strip()) == REPO_ROOT / 'config' / 'dds' / profile


def test_ros_env_bad_choice_is_one_line() -> None:
    env = dict(os.environ, SAQ_DDS='tcp')
    proc = subprocess.run(['bash', '-c', f'set -e; ROOT={REPO_ROOT}; source scripts/ros_env.sh; echo reached'],
                          cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and 'reached' not in proc.stdout
    assert proc.stderr.strip().splitlines() == ["ros_env: error: SAQ_DDS: 'tcp' is not one of shm, udp"]
