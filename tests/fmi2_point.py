"""Build the hand-written FMI 2.0 Co-Simulation test FMU ``point_archard``.

Sources: ``tests/data/point_archard_fmi2.c`` (the binary) and
``tests/data/point_archard_fmi2.xml`` (its modelDescription.xml; both carry
the same GUID). The FMU has one interface point with scalar variables named
unlike our fields (``contact_pressure``, ``slip_velocity``, ``friction``,
``temperature`` -> ``wear_depth``, ``wear_rate``), so a component needs a
variable map to drive it. ``fault="segfault"`` or ``"hang"`` builds a faulty copy whose
``fmi2DoStep`` crashes the process or never returns from a given time on (the isolation tests).
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
SOURCE = DATA / "point_archard_fmi2.c"
MODEL_DESCRIPTION = DATA / "point_archard_fmi2.xml"
MODEL_IDENTIFIER = "point_archard"
CFLAGS = ["-std=c11", "-O2", "-fPIC", "-shared", "-Wall"]
#: the faults a test FMU can be built with -> the C macros that plant them ({at}: fault_at)
FAULTS = {"segfault": ["-DFAULT_AT={at}"], "hang": ["-DFAULT_AT={at}", "-DFAULT_HANG"],
          "hang_instantiate": ["-DFAULT_INSTANTIATE", "-DFAULT_HANG"]}

#: Our field names -> the test FMU's variable names.
VARIABLE_MAP = {"p": "contact_pressure", "v": "slip_velocity", "mu": "friction",
                "T": "temperature", "h": "wear_depth", "hdot": "wear_rate"}


class PointFmuBuildError(RuntimeError):
    """The test FMU could not be compiled or packed."""


def build_point_fmu(tmp_dir: str | Path, *, state_access: bool = True, fault: str | None = None,
                    fault_at: float = 0.0) -> Path:
    """Compile and pack ``point_archard.fmu`` in ``tmp_dir``; return its path.

    ``state_access=False`` packs ``point_archard_no_state.fmu`` instead, whose model description
    declares ``canGetAndSetFMUstate="false"`` (the binary keeps the functions). ``fault``
    (a key of :data:`FAULTS`) packs ``point_archard_<fault>.fmu``, whose ``fmi2DoStep`` from
    the communication point ``fault_at`` (s) on segfaults or hangs, or whose
    ``fmi2Instantiate`` hangs.
    """
    import fmpy

    tmp_dir = Path(tmp_dir)
    cc = shutil.which("gcc")
    if cc is None:
        raise PointFmuBuildError("building the FMI 2.0 test FMU needs gcc, which is not on PATH")
    # FMI 2.0 names the binary folder by fmpy.platform ("linux64"), not the
    # FMI 3.0 platform tuple ("x86_64-linux").
    lib_rel = f"binaries/{fmpy.platform}/{MODEL_IDENTIFIER}{fmpy.sharedLibraryExtension}"
    variant = "" if state_access else "_no_state"
    defines = []
    if fault is not None:
        variant += f"_{fault}"
        defines = [flag.format(at=repr(fault_at)) for flag in FAULTS[fault]]
    lib = tmp_dir / f"point_archard{variant}_build" / lib_rel
    lib.parent.mkdir(parents=True, exist_ok=True)
    headers = Path(fmpy.__file__).parent / "c-code"
    cmd = [cc, *CFLAGS, *defines, f"-I{headers}", str(SOURCE), "-o", str(lib), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise PointFmuBuildError(
            f"gcc failed (exit {res.returncode}) building {SOURCE.name}:\n"
            f"  {' '.join(cmd)}\n{res.stderr.strip()}"
        )
    xml = MODEL_DESCRIPTION.read_text()
    if not state_access:
        declared = 'canGetAndSetFMUstate="true"'
        assert xml.count(declared) == 1, f"{MODEL_DESCRIPTION} does not declare {declared} once"
        xml = xml.replace(declared, 'canGetAndSetFMUstate="false"')
    fmu = tmp_dir / f"{MODEL_IDENTIFIER}{variant}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("modelDescription.xml", xml)
        zf.write(lib, lib_rel)
        zf.write(SOURCE, f"sources/{SOURCE.name}")
    return fmu
