"""Read skatesim's OpenSim exports back with the ``opensim`` package, in a process of its own.

Used by ``tests/test_export.py``. The ``opensim`` 4.6 wheel and the ``casadi`` 3.7 wheel cannot
share a Python process (``import casadi, opensim``: libosimMoco.so has an undefined casadi
symbol; ``import opensim, casadi``: no module named ``_casadi``), and the test process has
usually imported casadi already (skatesim's optimal-technique code). So the tests run this
script with ``subprocess.run([sys.executable, __file__, command, args...])``; it imports
``opensim`` only (never skatesim, never casadi) and prints one JSON object on stdout.

Commands
--------
``mot PATH``
    Read a ``.mot`` with ``opensim.Storage`` (``size``: rows, ``n_labels``: column labels
    including time, ``in_degrees``) and with ``opensim.TimeSeriesTable`` (``labels``: data
    columns, ``time``: (n,) s, ``data``: (n, n_columns)).
``loads XML T...``
    Load an ``ExternalLoads`` file (``data_file``, ``size``, and per force its name, body,
    frames and identifiers), attach each force, with the ``.mot`` it names as data source, to a
    small model (bodies ``calcn_l``, ``calcn_r`` on free joints), ``initSystem`` it and evaluate
    each ``ExternalForce``'s ``getForceAtTime`` / ``getPointAtTime`` at the times ``T...`` (s):
    ``at[name] = {"force": (k, 3), "point": (k, 3)}`` in the file's (OpenSim) axes.

Floats go through JSON with ``repr`` precision, so the numbers compared are OpenSim's doubles.
Any error inside OpenSim ends the script with a non-zero status and the traceback on stderr.
"""

from __future__ import annotations

import json
import os
import sys

BODIES = ("calcn_l", "calcn_r")  # the calcaneus bodies the export's ExternalForces apply to


def _vec3(v):
    return [v.get(k) for k in range(3)]


def read_mot(opensim, path):
    sto = opensim.Storage(path)
    table = opensim.TimeSeriesTable(path)
    return dict(size=sto.getSize(), n_labels=sto.getColumnLabels().getSize(), in_degrees=bool(sto.isInDegrees()),
                labels=list(table.getColumnLabels()), time=list(table.getIndependentColumn()),
                data=table.getMatrix().to_numpy().tolist())


def read_loads(opensim, xml, times):
    loads = opensim.ExternalLoads(xml, True)
    model = opensim.Model()
    for name in BODIES:
        body = opensim.Body(name, 1.0, opensim.Vec3(0), opensim.Inertia(0.01))
        model.addBody(body)
        model.addJoint(opensim.FreeJoint(f"free_{name[-1]}", model.getGround(), body))
    # the data file is named relative to the ExternalLoads file, as OpenSim's tools resolve it
    sto = opensim.Storage(os.path.join(os.path.dirname(os.path.abspath(xml)), loads.getDataFileName()))
    forces = []
    for i in range(loads.getSize()):
        f = loads.get(i)
        forces.append(dict(name=f.getName(), applied_to_body=f.get_applied_to_body(),
                           force_expressed_in_body=f.get_force_expressed_in_body(),
                           point_expressed_in_body=f.get_point_expressed_in_body(),
                           force_identifier=f.get_force_identifier(), point_identifier=f.get_point_identifier(),
                           torque_identifier=f.get_torque_identifier()))
        f = f.clone()
        f.setDataSource(sto)
        model.addForce(f)
    model.initSystem()
    at = {}
    for d in forces:
        f = opensim.ExternalForce.safeDownCast(model.getForceSet().get(d["name"]))
        at[d["name"]] = dict(force=[_vec3(f.getForceAtTime(t)) for t in times],
                             point=[_vec3(f.getPointAtTime(t)) for t in times])
    return dict(data_file=loads.getDataFileName(), size=loads.getSize(), forces=forces, at=at)


def main(argv):
    # OpenSim's logger writes to the C-level stdout; send it to stderr so stdout carries only the JSON
    out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    import opensim

    command, args = argv[0], argv[1:]
    if command == "mot":
        result = read_mot(opensim, args[0])
    elif command == "loads":
        result = read_loads(opensim, args[0], [float(t) for t in args[1:]])
    else:
        raise SystemExit(f"opensim_readback: unknown command {command!r} (mot, loads)")
    # a check for the tests: this process must stay free of what opensim cannot live with
    result["foreign_modules"] = sorted(m for m in sys.modules if m.split(".")[0] in ("casadi", "skatesim"))
    json.dump(result, out)
    out.flush()


if __name__ == "__main__":
    main(sys.argv[1:])
