"""Plants and controllers as Functional Mock-up Units (FMI 2.0), for the tools that import
models as FMUs: Simulink/Simscape, OpenModelica, Dymola, Hopsan, FMPy, and hardware-in-the-loop
rigs (dSPACE, NI VeriStand, Speedgoat).

>>> import servohex as sx
>>> plant = sx.fmu.export("hahn-map", plant="NMNPLV", path="plant.fmu")
>>> controller = sx.fmu.export("hahn-map", controller="FL-RMNP", path="fl-rmnp.fmu")
>>> import zipfile
>>> sorted(n for n in zipfile.ZipFile(plant).namelist() if not n.startswith("binaries/"))
['modelDescription.xml', 'resources/config.toml', 'resources/servohex-fmu.toml']

A plant FMU does co-simulation and model exchange: inputs ``u[1]`` … ``u[n]`` (the valve
commands), outputs every measurement the plant provides (``z[i]``, ``z_dot[i]``, ``p_i[i]``,
``spool[i]``, ``pose.x`` … ``pose.psi``, ``velocity.*``, ``pose_rate.*``, accelerations), the
leg forces, supply flows and end-stop contacts; tunable parameters (masses, supply pressure,
friction, valve bandwidth, end stops) and the start pose ``initial_pose.*``. A controller FMU
does co-simulation: inputs the measurements it reads (named as the plant's outputs) and the
reference ``reference.pose.*`` … ``reference.jerk.*``, outputs ``u[i]``. ``fmi2DoStep`` takes
any multiple of the sample time. docs/fmi.md lists every variable and shows an FMPy master.

The FMU's binary is the Rust core alone (no Python), carried inside this package's extension:
exporting needs no compiler. It is built for the platform the package was built on.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

from . import _core, files
from .config import Config, load

__all__ = ["export"]

# the zip entries' time: a fixed one, so that the same export gives the same file
_ENTRY_TIME = (1980, 1, 1, 0, 0, 0)


def export(
    config: Config | str | os.PathLike[str],
    *,
    path: str | os.PathLike[str],
    plant: str | None = None,
    controller: str | None = None,
    ts: float | None = None,
    integrator: str = "rk4",
    substeps: int | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-8,
    h_min: float = 1e-9,
    hydraulic_valve: str | None = None,
    chambers: str | None = None,
    friction: str | None = None,
    end_stops: bool | None = None,
) -> Path:
    """Writes the FMU of ``plant`` or ``controller`` of ``config`` to ``path`` (atomically).

    Args:
        config: a :class:`servohex.Config`, or a preset name or TOML path for
            :func:`servohex.load`; the FMU carries it (``resources/config.toml``).
        path: the ``.fmu`` file to write.
        plant: a plant name (see :func:`servohex.plants`), for a plant FMU.
        controller: a built-in controller name (see :func:`servohex.controllers`), for a
            controller FMU. Exactly one of ``plant`` and ``controller``.
        ts: the sample time T_s (s), the FMU's internal step: ``fmi2DoStep`` takes n T_s;
            default ``simulation.sample_time`` of the config.
        integrator, substeps, rtol, atol, h_min: how a plant is integrated over one sample in
            co-simulation, as for :func:`servohex.simulate`.
        hydraulic_valve: ``"servovalve"`` or ``"proportional"``: the valve of a hydraulic plant
            (default the servovalve), or the one a controller's command drives.
        chambers, friction, end_stops: plant options, as for :func:`servohex.simulate`.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        ArgumentError: neither or both of ``plant`` and ``controller``, an unknown name or
            option, or an extension built without the FMU binary.
        ConfigError: the config cannot host the plant or the controller.
    """
    if plant is not None and controller is None:
        kind, name = "plant", plant
    elif controller is not None and plant is None:
        kind, name = "controller", controller
    else:
        raise _core.ArgumentError("argument: an FMU is a plant or a controller: give exactly one of plant= and controller=")
    cfg = config if isinstance(config, Config) else load(config)
    _, _, entries = _core.fmu_files(
        cfg._inner,
        kind=kind,
        name=name,
        hydraulic_valve=hydraulic_valve,
        chambers=chambers,
        friction=friction,
        end_stops=end_stops,
        sample_time=ts,
        integrator=integrator,
        substeps=substeps,
        rtol=rtol,
        atol=atol,
        h_min=h_min,
    )
    target = Path(path)
    with files.atomic(target) as f, zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for entry, content in entries:
            info = zipfile.ZipInfo(entry, date_time=_ENTRY_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            # rw-r--r--, the binary rwxr-xr-x
            info.external_attr = (0o755 if entry.startswith("binaries/") else 0o644) << 16
            archive.writestr(info, content)
    return target
