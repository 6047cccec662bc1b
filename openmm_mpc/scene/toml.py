"""A scene's TOML form: one table per part, named like the Scene's fields, keys like the parts' fields.

Quantities carry their unit in the key (``cell_size_nm``, ``rotation_angle_deg``); counts, flags
and choices are named as in Python (``collision_interval``, ``buffer_cells``, ``platform``). A file
written before the sections were named after the Python fields is refused with a message that
names each old key and its new name (:data:`RENAMED`).
"""

import os
import tomllib

import tomli_w

from openmm_mpc.physics.collision import SRDCollision
from openmm_mpc.physics.geometry import geometry_from_dict
from openmm_mpc.physics.identity import identity_from_dict
from openmm_mpc.scene.body_force import BodyForce
from openmm_mpc.scene.parts import LennardJones, PeriodicBox, StatePoint
from openmm_mpc.scene.region_change import region_change_from_dict
from openmm_mpc.scene.settings import ExecutionSettings, RunSettings

#: Table name -> reader, for the Scene fields that are parts; a table is named like its field.
PART_READERS = {"lennard_jones": LennardJones.from_dict, "state": StatePoint.from_dict, "box": PeriodicBox.from_dict,
                "geometry": lambda data, section: geometry_from_dict(data),
                "collision": SRDCollision.from_dict,
                "identity": lambda data, section: identity_from_dict(data),
                "run": RunSettings.from_dict, "execution": ExecutionSettings.from_dict,
                "region_change": lambda data, section: region_change_from_dict(data),
                "body_force": BodyForce.from_dict}
REQUIRED = ("lennard_jones", "state", "box", "geometry", "collision")
#: The buffer-force table file, ``[buffer] table = "path"`` (relative to the scene file), and how far it
#: reaches into the core, ``core_reach_nm`` (Scene.buffer_core_reach; absent: 0).
BUFFER_SECTION = "buffer"
#: A solute, ``[solute] system = "molecule.xml"``, ``positions = "molecule.pdb"`` (relative to the scene file).
SOLUTE_SECTION = "solute"

#: Names of the format before [collision] and [execution] (openmm-mpc 0.1), with what replaced them.
RENAMED = {
    "mpc": "mpc: this section is now [collision]; rename it, with collision_interval_steps -> collision_interval, "
           "and move the thermostat_* keys without their prefix into a [collision.thermostat] table "
           "(thermostat_temperature_K -> temperature_K, ...); 'thermostat = true' is that table's presence, "
           "'thermostat = false' its absence",
    "run.platform": "run.platform: this key is now execution.platform; move it to [execution]",
    "run.backend": "run.backend: this key is now execution.backend; move it to [execution]",
    "run.neighbor_list_skin_nm": "run.neighbor_list_skin_nm: this key is now execution.neighbor_list_skin_nm; "
                                 "move it to [execution]",
}


def _refuse_renamed(data):
    present = [name for name in RENAMED if (name in data if "." not in name
                                            else name.split(".")[1] in data.get(name.split(".")[0], {}))]
    if present:
        raise ValueError("scene: written in the format before openmm-mpc named its TOML like its Python fields; "
                         + "; ".join(RENAMED[name] for name in present))


def scene_to_dict(scene):
    """The scene as a dict of TOML tables (MD units, named in each key)."""
    data = {name: getattr(scene, name).to_dict() for name in PART_READERS if getattr(scene, name) is not None}
    if scene.buffer_force_table is not None:
        data[BUFFER_SECTION] = {"table": scene.buffer_force_table}
    if scene.buffer_core_reach != 0.0:
        data.setdefault(BUFFER_SECTION, {})["core_reach_nm"] = scene.buffer_core_reach
    if scene.solute is not None:
        data[SOLUTE_SECTION] = scene.solute.to_dict()
    return data


def scene_arguments(data, base_directory=None):
    """Scene constructor arguments from a dict of TOML tables; a relative table path is taken from
    ``base_directory``."""
    _refuse_renamed(data)
    sections = set(PART_READERS) | {BUFFER_SECTION, SOLUTE_SECTION}
    unknown = set(data) - sections
    if unknown:
        raise ValueError(f"scene: unknown sections {sorted(unknown)}; allowed: {sorted(sections)}")
    missing = [name for name in REQUIRED if name not in data]
    if missing:
        raise ValueError(f"scene: missing sections {missing}")
    arguments = {name: reader(data[name], name) for name, reader in PART_READERS.items() if name in data}
    arguments["buffer_force_table"], arguments["buffer_core_reach"] = _buffer_arguments(data.get(BUFFER_SECTION, {}),
                                                                                        base_directory)
    if SOLUTE_SECTION in data:
        from openmm_mpc.solute.part import Solute

        arguments["solute"] = Solute.from_dict(data[SOLUTE_SECTION], base_directory)
    return arguments


def dumps(data):
    return "# openmm-mpc scene; units are in the key names (OpenMM MD units)\n" + tomli_w.dumps(data)


def load(path):
    """The tables of the TOML file ``path`` and the directory relative paths in it start from.

    A missing file, a directory, an unreadable file or a TOML syntax error raises ValueError
    naming the file (and, for a syntax error, the line and column).
    """
    path = os.fspath(path)
    if os.path.isdir(path):
        raise ValueError(f"config: {path} is a directory; allowed: a scene TOML file")
    if not os.path.isfile(path):
        raise ValueError(f"config: no such file {path}; allowed: an existing scene TOML file")
    try:
        with open(path, "rb") as stream:
            return tomllib.load(stream), os.path.dirname(os.path.abspath(path))
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"config: {path} is not valid TOML: {error}") from None
    except OSError as error:
        raise ValueError(f"config: cannot read {path} ({error.strerror})") from None


def _buffer_arguments(section, base_directory):
    """The [buffer] table's path (None if absent) and core reach (the Scene checks its value)."""
    section = dict(section)
    table = section.pop("table", None)
    core_reach = section.pop("core_reach_nm", 0.0)
    if section:
        raise ValueError(f"buffer: unknown keys {sorted(section)}; allowed: ['core_reach_nm', 'table']")
    if table is not None and not isinstance(table, str):
        raise ValueError(f"buffer.table: must be a file path string, got {table!r}")
    if table is not None and not (os.path.isabs(table) or base_directory is None):
        table = os.path.join(base_directory, table)
    return table, core_reach
