"""The FMUs' platforms (issue 24): a linux64 binary for glibc >= 2.17 and a win64 DLL.

- Every FMU (and the FMUs inside PedalOnBench.ssp) carries
  `binaries/linux64/<id>.so` needing no `GLIBC_` symbol version above 2.17,
  read from its `.gnu.version_r` section, and `binaries/win64/<id>.dll`,
  which imports Windows system DLLs only.
- The win64 DLLs of MRBrakeDriver and MRBrakePedal, driven under Wine by
  `.ci/cross/fmu_master.c` compiled with MinGW-w64, give the same trace as
  the linux64 binaries driven by the same C master compiled natively (within
  1e-9 in every output, the force in N); an FMU state serialized on one
  platform is the same bytes on the other and continues the run there.

The cross toolchains come from `.ci/cross/toolchains.sh` (tests/run_all.sh
runs it); without them build.rs packs the native linux64 binary only, and
these tests fail, saying so.
"""

import io
import os
import shutil
import struct
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import pytest

from conftest import FMU_DIR, ROOT, packed

GLIBC_FLOOR = (2, 17)
MODELS = ('MRBrakePedal', 'MRBrakeBench', 'MRBrakeDriver')
MASTER = os.path.join(ROOT, '.ci', 'cross', 'fmu_master.c')
INSTALL = 'install the cross toolchains with `bash .ci/cross/toolchains.sh` (tests/run_all.sh does), ' \
          'then `cargo build --release` repacks the FMUs'
# What a Rust cdylib for Windows may import: the system's own DLLs, no MinGW runtime.
WINDOWS_SYSTEM_DLLS = {'kernel32.dll', 'ntdll.dll', 'msvcrt.dll', 'advapi32.dll', 'bcrypt.dll',
                       'bcryptprimitives.dll', 'userenv.dll', 'ws2_32.dll', 'synchronization.dll',
                       'ucrtbase.dll', 'user32.dll', 'shell32.dll', 'ole32.dll'}


def glibc_versions(elf):
    """The `GLIBC_x.y[.z]` versions an ELF64 little-endian object needs (.gnu.version_r), as tuples."""
    assert elf[:6] == b'\x7fELF\x02\x01', 'not an ELF64 little-endian file'
    shoff, = struct.unpack_from('<Q', elf, 0x28)
    shentsize, shnum = struct.unpack_from('<HH', elf, 0x3A)
    sections = [struct.unpack_from('<IIQQQQIIQQ', elf, shoff + k * shentsize) for k in range(shnum)]
    versions = set()
    for _name, kind, _flags, _addr, offset, _size, link, _info, _align, _entsize in sections:
        if kind != 0x6ffffffe:      # SHT_GNU_verneed
            continue
        strings = sections[link][4]

        def name(at):
            end = elf.index(b'\0', strings + at)
            return elf[strings + at:end].decode()
        need = offset
        while True:
            _version, count, _file, aux, next_need = struct.unpack_from('<HHIII', elf, need)
            at = need + aux
            for _ in range(count):
                _hash, _flags2, _other, vna_name, vna_next = struct.unpack_from('<IHHII', elf, at)
                text = name(vna_name)
                if text.startswith('GLIBC_') and text[6:7].isdigit():
                    versions.add(tuple(int(p) for p in text[6:].split('.')))
                at += vna_next
            if next_need == 0:
                break
            need += next_need
    return versions


def archives():
    """(label, ZipFile) of each FMU in target/fmu and inside PedalOnBench.ssp."""
    out = []
    for model in MODELS:
        out.append((f'{model}.fmu', model, zipfile.ZipFile(packed(f'{model}.fmu'))))
    ssp = zipfile.ZipFile(packed('PedalOnBench.ssp'))
    for model in MODELS:
        inner = io.BytesIO(ssp.read(f'resources/{model}.fmu'))
        out.append((f'PedalOnBench.ssp/resources/{model}.fmu', model, zipfile.ZipFile(inner)))
    return out


def member(archive, name, label):
    if name not in archive.namelist():
        pytest.fail(f'{label} has no {name} ({sorted(archive.namelist())}): {INSTALL}', pytrace=False)
    return archive.read(name)


def test_the_parser_reads_a_native_binary():
    """The check below is not vacuous: the Python running this needs glibc versions above 2.17 here."""
    with open(os.path.realpath('/proc/self/exe'), 'rb') as f:
        versions = glibc_versions(f.read())
    assert versions and max(versions) > GLIBC_FLOOR, versions


def test_linux64_binaries_need_at_most_glibc_2_17():
    for label, model, archive in archives():
        so = member(archive, f'binaries/linux64/{model}.so', label)
        versions = glibc_versions(so)
        assert versions, f'{label}: no GLIBC_ version needed at all? (not a dynamic glibc object)'
        above = sorted(v for v in versions if v[:2] > GLIBC_FLOOR)
        assert not above, (f'{label}: binaries/linux64/{model}.so needs GLIBC_'
                           + ', GLIBC_'.join('.'.join(map(str, v)) for v in above)
                           + f', above the floor 2.17: {INSTALL}')


def test_every_fmu_carries_win64_and_says_so():
    for label, model, archive in archives():
        dll = member(archive, f'binaries/win64/{model}.dll', label)
        assert dll[:2] == b'MZ', f'{label}: binaries/win64/{model}.dll is no PE file'
        # PE32+ (0x20b) for x86-64 (machine 0x8664).
        pe, = struct.unpack_from('<I', dll, 0x3C)
        assert dll[pe:pe + 4] == b'PE\0\0'
        machine, = struct.unpack_from('<H', dll, pe + 4)
        magic, = struct.unpack_from('<H', dll, pe + 24)
        assert (machine, magic) == (0x8664, 0x20b), f'{label}: not an x86-64 PE32+ DLL'
        html = archive.read('documentation/index.html').decode()
        assert 'glibc ≥ 2.17' in html and 'win64' in html, f'{label}: documentation/index.html names no platforms'
        xml = archive.read('modelDescription.xml').decode()
        assert f'modelIdentifier="{model}"' in xml


def tool(name, *fallbacks):
    for candidate in (shutil.which(name), *fallbacks):
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    pytest.fail(f'{name} not found: {INSTALL}', pytrace=False)


def test_win64_dll_imports_no_mingw_runtime():
    objdump = tool('x86_64-w64-mingw32-objdump')
    archive = zipfile.ZipFile(packed('MRBrakePedal.fmu'))
    dll = member(archive, 'binaries/win64/MRBrakePedal.dll', 'MRBrakePedal.fmu')
    path = os.path.join(FMU_DIR, 'MRBrakePedal.dll.test')
    with open(path, 'wb') as f:
        f.write(dll)
    try:
        dump = subprocess.run([objdump, '-p', path], capture_output=True, text=True, check=True).stdout
    finally:
        os.remove(path)
    imports = {line.split(':', 1)[1].strip().lower() for line in dump.splitlines() if 'DLL Name:' in line}
    assert imports and imports <= WINDOWS_SYSTEM_DLLS, f'imports beyond Windows system DLLs: {imports}'


def guid_and_outputs(archive):
    root = ET.fromstring(archive.read('modelDescription.xml'))
    outputs = [(v.get('name'), v.get('valueReference')) for v in root.iter('ScalarVariable')
               if v.get('causality') == 'output' and v.find('Real') is not None]
    return root.get('guid'), outputs


def read_trace(text):
    return [[float(x) for x in line.split(',')] for line in text.splitlines()]


@pytest.fixture(scope='module')
def platforms(tmp_path_factory):
    """The C master built for both platforms, the FMUs' binaries beside it, and a runner for each."""
    work = tmp_path_factory.mktemp('platforms')
    gcc_win = tool('x86_64-w64-mingw32-gcc')
    wine = tool('wine64', '/usr/lib/wine/wine64')
    cc = tool('cc')
    pedal = zipfile.ZipFile(packed('MRBrakePedal.fmu'))
    driver = zipfile.ZipFile(packed('MRBrakeDriver.fmu'))
    for archive, model in ((pedal, 'MRBrakePedal'), (driver, 'MRBrakeDriver')):
        for platform, suffix in (('linux64', '.so'), ('win64', '.dll')):
            name = f'{model}{suffix}'
            (work / name).write_bytes(member(archive, f'binaries/{platform}/{name}', f'{model}.fmu'))
    subprocess.run([cc, '-O2', '-std=c99', '-Wall', '-Werror', '-o', str(work / 'master'), MASTER, '-ldl'],
                   check=True)
    subprocess.run([gcc_win, '-O2', '-std=c99', '-Wall', '-Werror', '-o', str(work / 'master.exe'), MASTER],
                   check=True)
    pedal_guid, outputs = guid_and_outputs(pedal)
    driver_guid, _ = guid_and_outputs(driver)
    vrs = ','.join(vr for _, vr in outputs)
    env = dict(os.environ, WINEPREFIX=str(work / 'wineprefix'), WINEDEBUG='-all',
               WINEDLLOVERRIDES='mscoree,mshtml=')   # no Mono or Gecko installer prompts

    def run(platform, state_out, state_in=None):
        # ramp-medium (driver scenario 2) through RTZRC (controller_mode 2), 1 ms steps to 6 s.
        if platform == 'linux64':
            command = [str(work / 'master'), './MRBrakePedal.so', pedal_guid, './MRBrakeDriver.so']
        else:
            command = [wine, 'master.exe', 'MRBrakePedal.dll', pedal_guid, 'MRBrakeDriver.dll']
        command += [driver_guid, '2', '2', '0.001', '6.0', vrs, '3.0', state_out]
        if state_in:
            command.append(state_in)
        result = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True, timeout=600)
        assert result.returncode == 0, f'{platform} master failed ({result.returncode}):\n{result.stderr[-4000:]}'
        return read_trace(result.stdout)

    return run, work, [name for name, _ in outputs]


def worst_difference(a, b, names, start=0):
    assert len(a) == len(b) == 6001
    worst = {}
    for ra, rb in zip(a[start:], b[start:]):
        assert ra[0] == rb[0]
        for k, name in enumerate(['pedal_displacement'] + names):
            d = abs(ra[k + 1] - rb[k + 1])
            if d > worst.get(name, (-1.0,))[0]:
                worst[name] = (d, ra[0])
    return worst


def test_win64_under_wine_matches_linux64(platforms):
    run, work, names = platforms
    linux = run('linux64', 'linux.state')
    win = run('win64', 'win.state')
    worst = worst_difference(linux, win, names)
    print('largest |win64 - linux64| per output (value, at t):', worst)
    assert max(row[names.index('pedal_force') + 2] for row in linux) > 300.0   # pressed to full stroke
    for name, (d, t) in worst.items():
        assert d <= 1e-9, f'{name} differs by {d:g} at t = {t} s between win64 (Wine) and linux64'
    # A state serialized at 3 s: the same bytes on both platforms.
    assert (work / 'win.state').read_bytes() == (work / 'linux.state').read_bytes()


def test_fmu_state_crosses_platforms(platforms):
    run, work, names = platforms
    linux = run('linux64', 'linux-a.state')
    # Each platform continues from the other's state at 3 s (row 3000).
    win_from_linux = run('win64', 'win-b.state', 'linux-a.state')
    linux_from_win = run('linux64', 'linux-c.state', 'win-b.state')
    for other in (win_from_linux, linux_from_win):
        for name, (d, t) in worst_difference(linux, other, names, start=3000).items():
            assert d <= 1e-9, f'{name} differs by {d:g} at t = {t} s after crossing platforms'
