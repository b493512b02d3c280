"""3MF: the print with its labelled regions as colours.

A 3MF file is an OPC zip package: ``[Content_Types].xml``, ``_rels/.rels`` and
the model part ``3D/3dmodel.model`` (3MF core specification 1.3, unit
millimetre).

The print is written as **one object, one closed mesh**, with a
``<basematerials>`` group holding one material per label (its name and
``displaycolor``) and every triangle naming its region's material (``pid``,
``p1``), as the core specification provides for per-triangle colour. A
region of a closed solid is not itself closed (a disk ring is a band of the
surface), so splitting the regions into separate objects would hand the
slicer open, non-manifold parts; one object keeps the solid a slicer accepts
without repair.

For multi-material printing, the triangles of the labelled regions that
mean something (rings of a disk, tiles of a tiling: ``regions``) are painted
with one extruder each, region ``k`` of those in use with extruder ``k + 1``,
in the two per-triangle attributes slicers read:

* ``slic3rpe:mmu_segmentation``, read by PrusaSlicer (and its forks);
* ``paint_color``, read by Bambu Studio and OrcaSlicer (their 3MF reader's
  ``MMU_SEGMENTATION_ATTR``).

Both hold the same TriangleSelector code of a whole triangle in one state
(extruder 1 ``4``, 2 ``8``, 3 ``0C``, 4 ``1C``, ... 15 ``CC``: the table the
slicers themselves use). Faces of any other label (the base and the supports
the support stage adds) are not painted: they print with the object's
extruder, extruder 1, as the first region does, so a print needs as many
filaments as it has regions in use. Painting is written only when 2 to 15
regions are in use; with one region (or none) the file holds no painting and
a slicer prints it with one filament. Cura reads neither attribute: it shows
the print as one object in one colour. The ``<basematerials>`` colours say
the same: base and supports carry the first region's colour.

With ``slicer_config`` (the hand-off of ``support.supports: slicer``, see
:mod:`fabkit.io.slicer_config`) the package also holds PrusaSlicer's
``Metadata/Slic3r_PE.config``, and ``offset_mm`` places the build item (the
middle of the bed those settings describe), so that the file opens ready to
slice.

The bytes are deterministic: fixed entry order, fixed timestamps (1980-01-01),
fixed permissions, numbers formatted the same way every time.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import Mapping, Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

CORE_NS = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
SLIC3RPE_NS = "http://schemas.slic3r.org/3mf/2017/06"
MODEL_PATH = "3D/3dmodel.model"
MODEL_CONTENT_TYPE = "application/vnd.ms-package.3dmanufacturing-3dmodel+xml"
REL_3DMODEL = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"

#: Colours of labels 0, 1, 2, ... (sRGB, distinguishable, cycled past the end).
PALETTE = (
    "#4C78A8", "#F58518", "#54A24B", "#E45756", "#72B7B2", "#EECA3B",
    "#B279A2", "#FF9DA6", "#9D755D", "#BAB0AC", "#1F77B4", "#2CA02C",
)

#: PrusaSlicer paints with at most this many extruders.
MAX_PAINT_EXTRUDERS = 15

_CONTENT_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">'
    '<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>'
    f'<Default Extension="model" ContentType="{MODEL_CONTENT_TYPE}"/>'
    "</Types>\n"
)
_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n'
    '<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">'
    f'<Relationship Target="/{MODEL_PATH}" Id="rel0" Type="{REL_3DMODEL}"/>'
    "</Relationships>\n"
)


#: [Content_Types].xml of a package that also holds a ``.config`` entry.
_CONTENT_TYPES_CONFIG = _CONTENT_TYPES.replace("</Types>", '<Default Extension="config" ContentType="text/plain"/></Types>')


def _hex_color(c) -> str:
    """'#RRGGBBAA' from '#RGB', '#RRGGBB', '#RRGGBBAA' or an RGB(A) tuple of floats in [0, 1]."""
    if isinstance(c, str):
        s = c.lstrip("#")
        if len(s) == 3:
            s = "".join(ch * 2 for ch in s)
        if len(s) == 6:
            s += "FF"
        if len(s) != 8 or any(ch not in "0123456789abcdefABCDEF" for ch in s):
            raise ValueError(f"colour {c!r}: expected '#RRGGBB' or '#RRGGBBAA'")
        return "#" + s.upper()
    v = np.asarray(c, dtype=np.float64).ravel()
    if len(v) not in (3, 4) or (v < 0).any() or (v > 1).any():
        raise ValueError(f"colour {c!r}: expected 3 or 4 floats in [0, 1]")
    if len(v) == 3:
        v = np.append(v, 1.0)
    return "#" + "".join(f"{int(round(255 * x)):02X}" for x in v)


def _paint_code(extruder: int) -> str:
    """The TriangleSelector code of a whole triangle painted with ``extruder`` (1-15)."""
    if extruder < 3:
        return "%X" % (extruder << 2)
    return "%X" % (extruder - 3) + "C"


def region_extruders(face_labels: np.ndarray, n_labels: int, regions: Sequence[int] | None = None) -> np.ndarray:
    """The extruder each label prints with.

    Parameters
    ----------
    face_labels : (m,) int
        Label of each face.
    n_labels : int
        Number of label values.
    regions : sequence of int, optional
        The labels that are regions of their own (the model's rings or
        tiles); default every label. Others (base, supports) print with
        extruder 1.

    Returns
    -------
    (n_labels,) int64
        Extruder of each label, 1-based: the ``k``-th region in use (in label
        order) gets ``k + 1``; 0 for a label that is not painted (it prints
        with the object's extruder, 1). All 0 when fewer than 2 or more than
        :data:`MAX_PAINT_EXTRUDERS` regions are in use.
    """
    labels = np.asarray(face_labels, np.int64).reshape(-1)
    out = np.zeros(n_labels, np.int64)
    wanted = np.arange(n_labels) if regions is None else np.asarray(sorted(set(int(r) for r in regions)), np.int64)
    used = np.intersect1d(np.unique(labels), wanted)
    if 2 <= len(used) <= MAX_PAINT_EXTRUDERS:
        out[used] = np.arange(1, len(used) + 1)
    return out


def label_colours(face_labels: np.ndarray, n_labels: int, regions: Sequence[int] | None = None) -> list[str]:
    """The default colour of each label, ``'#RRGGBBAA'``: :data:`PALETTE` by label.

    With ``regions`` given, the labels that are not regions (base, supports)
    take the colour of the first region in use, whose filament they print in.
    """
    cols = [PALETTE[i % len(PALETTE)] + "FF" for i in range(n_labels)]
    if regions is not None:
        own = {int(r) for r in regions}
        in_use = sorted(own & {int(x) for x in np.unique(np.asarray(face_labels, np.int64))})
        if in_use:
            cols = [c if i in own else cols[in_use[0]] for i, c in enumerate(cols)]
    return cols


def _zip(entries: Sequence[tuple[str, bytes]]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in entries:
            zi = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            zi.compress_type = zipfile.ZIP_DEFLATED
            zi.create_system = 3
            zi.external_attr = 0o644 << 16
            zf.writestr(zi, data, compresslevel=6)
    return buf.getvalue()


def model_xml(
    vertices: np.ndarray,
    faces: np.ndarray,
    face_labels: np.ndarray | None = None,
    label_names: Sequence[str] | None = None,
    colors: Sequence | None = None,
    title: str = "fabkit print",
    regions: Sequence[int] | None = None,
    offset_mm: Sequence[float] | None = None,
) -> str:
    """The text of ``3D/3dmodel.model``; see :func:`threemf_bytes`."""
    V = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(F) and (F.min() < 0 or F.max() >= len(V)):
        raise ValueError(f"face indices must lie in [0, {len(V)}), got [{F.min()}, {F.max()}]")
    labels = np.zeros(len(F), np.int64) if face_labels is None else np.asarray(face_labels, np.int64).reshape(-1)
    if len(labels) != len(F):
        raise ValueError(f"{len(labels)} face labels for {len(F)} faces")
    if len(labels) and labels.min() < 0:
        raise ValueError(f"face labels must be >= 0, got {labels.min()}")
    n_labels = max(int(labels.max(initial=0)) + 1, len(label_names or ()))
    names = list(label_names or ()) + [f"region {i}" for i in range(len(label_names or ()), n_labels)]
    if colors is None:
        cols = label_colours(labels, n_labels, regions)
    else:
        if len(colors) < n_labels:
            raise ValueError(f"{len(colors)} colours for {n_labels} labels")
        cols = [_hex_color(c) for c in colors[:n_labels]]

    extruder = region_extruders(labels, n_labels, regions)
    paint = bool(extruder.any())
    codes = np.full(n_labels, "", dtype=object)
    for lab in np.flatnonzero(extruder):
        code = _paint_code(int(extruder[lab]))
        codes[lab] = f' slic3rpe:mmu_segmentation="{code}" paint_color="{code}"'
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>\n',
        f'<model unit="millimeter" xml:lang="en-US" xmlns="{CORE_NS}" xmlns:slic3rpe="{SLIC3RPE_NS}">\n',
        '<metadata name="Application">fabkit</metadata>\n',
        f"<metadata name=\"Title\">{quoteattr(title)[1:-1]}</metadata>\n",
        '<metadata name="slic3rpe:MmPaintingVersion">1</metadata>\n' if paint else "",
        "<resources>\n",
        '<basematerials id="1">\n',
    ]
    out += [f"<base name={quoteattr(str(n))} displaycolor=\"{c}\"/>\n" for n, c in zip(names, cols)]
    out.append("</basematerials>\n")
    majority = int(np.bincount(labels, minlength=n_labels).argmax()) if len(labels) else 0
    out.append(f'<object id="2" type="model" name={quoteattr(title)} pid="1" pindex="{majority}">\n<mesh>\n<vertices>\n')
    out += [f'<vertex x="{x:.9g}" y="{y:.9g}" z="{z:.9g}"/>\n' for x, y, z in V.tolist()]
    out.append("</vertices>\n<triangles>\n")
    out += [
        f'<triangle v1="{a}" v2="{b}" v3="{c}" pid="1" p1="{lab}"{codes[lab]}/>\n'
        for (a, b, c), lab in zip(F.tolist(), labels.tolist())
    ]
    item = '<item objectid="2"/>'
    if offset_mm is not None:
        tx, ty, tz = (float(v) for v in offset_mm)
        item = f'<item objectid="2" transform="1 0 0 0 1 0 0 0 1 {tx:.9g} {ty:.9g} {tz:.9g}"/>'
    out.append(f"</triangles>\n</mesh>\n</object>\n</resources>\n<build>\n{item}\n</build>\n</model>\n")
    return "".join(out)


def threemf_bytes(
    vertices: np.ndarray,
    faces: np.ndarray,
    face_labels: np.ndarray | None = None,
    label_names: Sequence[str] | None = None,
    colors: Sequence | None = None,
    title: str = "fabkit print",
    regions: Sequence[int] | None = None,
    slicer_config: Mapping[str, str] | None = None,
    offset_mm: Sequence[float] | None = None,
) -> bytes:
    """Encode a closed mesh with labelled regions as a 3MF package.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int, counter-clockwise seen from outside
    face_labels : (m,) int, optional
        Region of each face, 0 when omitted.
    label_names : list of str, optional
        Name of each label value (materials are named after them).
    colors : list, optional
        One colour per label: ``'#RRGGBB'``, ``'#RRGGBBAA'`` or RGB(A) floats
        in [0, 1]; default :data:`PALETTE`.
    title : str
        The object's name and the file's Title metadata.
    regions : sequence of int, optional
        The labels painted with an extruder each (see
        :func:`region_extruders`); default every label. The other labels'
        faces are not painted and, with the default colours, take the first
        region's colour.
    slicer_config : mapping of str to str, optional
        PrusaSlicer settings (key, value as text) written to
        ``Metadata/Slic3r_PE.config``
        (:func:`fabkit.io.slicer_config.config_text`); none when omitted.
    offset_mm : (3,) float, mm, optional
        Translation of the build item (the mesh's vertices stay as given);
        none when omitted.

    Returns
    -------
    bytes
        The zip package; the same input gives the same bytes.
    """
    xml = model_xml(vertices, faces, face_labels, label_names, colors, title, regions, offset_mm)
    entries = [
        ("[Content_Types].xml", (_CONTENT_TYPES if slicer_config is None else _CONTENT_TYPES_CONFIG).encode()),
        ("_rels/.rels", _RELS.encode()),
        (MODEL_PATH, xml.encode("utf-8")),
    ]
    if slicer_config is not None:
        from fabkit.io.slicer_config import CONFIG_PATH, config_text

        entries.append((CONFIG_PATH, config_text(slicer_config).encode("utf-8")))
    return _zip(entries)


def write_threemf(path: str | Path, *args, **kwargs) -> None:
    """Write :func:`threemf_bytes` to ``path`` atomically."""
    from fabkit.artifact import atomic_write_bytes

    atomic_write_bytes(Path(path), threemf_bytes(*args, **kwargs))


def read_threemf(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Read the meshes of a 3MF file (every object of the build, transforms ignored).

    Returns
    -------
    vertices : (n, 3) float64, in the file's unit
    faces : (m, 3) int64
    face_labels : (m,) int32
        The triangle's base material index (``p1``, else the object's
        ``pindex``), 0 without materials.
    label_names : list of str
        Names of the first base material group's entries.
    """
    import xml.etree.ElementTree as ET

    ns = {"m": CORE_NS}
    with zipfile.ZipFile(path) as zf:
        root = ET.fromstring(zf.read(MODEL_PATH))
    names = [b.get("name", "") for b in root.findall("m:resources/m:basematerials/m:base", ns)]
    verts, tris, labs = [], [], []
    offset = 0
    for obj in root.findall("m:resources/m:object", ns):
        mesh = obj.find("m:mesh", ns)
        if mesh is None:
            continue
        default = int(obj.get("pindex", 0))
        # the 3MF core schema requires x, y, z and v1, v2, v3; get() is typed as maybe None
        v = [[float(e.get(k)) for k in ("x", "y", "z")] for e in mesh.findall("m:vertices/m:vertex", ns)]  # type: ignore[arg-type]
        t = mesh.findall("m:triangles/m:triangle", ns)
        verts += v
        tris += [[int(e.get(k)) + offset for k in ("v1", "v2", "v3")] for e in t]  # type: ignore[arg-type]
        labs += [int(e.get("p1", default)) for e in t]
        offset += len(v)
    return (
        np.array(verts, np.float64).reshape(-1, 3),
        np.array(tris, np.int64).reshape(-1, 3),
        np.array(labs, np.int32),
        names,
    )
