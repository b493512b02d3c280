"""From an intrinsic mesh to flat pieces and their seams: the paper template before it is drawn.

:func:`make_pieces` cuts (:mod:`~fabkit.paper.cut`), lays every piece flat
(:mod:`~fabkit.paper.flatten`) and finds the seams
(:mod:`~fabkit.paper.seams`). Bands are cut into more segments until every
piece fits the page (with its tabs) and bends through at most
:data:`MAX_TURN`: an annular strip between rows of lengths ``l_in`` and
``l_out``, ``w`` apart, lies flat as an annular sector of angle
``(l_out - l_in) / w``, and one that turned further would overlap itself on
paper. Strips are cut narrower until every edge is within the
tolerance of its hyperbolic length.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fabkit.paper.coords import BAND_KINDS

#: an annular piece bends through at most this angle (radians) from end to end
MAX_TURN = 1.25 * np.pi
#: a strip is narrowed this much when an edge is off by more than the tolerance
NARROWING = 0.75


@dataclass
class Piece:
    """One flat piece.

    Attributes
    ----------
    number : int
        Printed on the piece (1, 2, ...).
    vertices : (n,) int64
        Mesh vertex id of each local vertex.
    faces : (t, 3) int64
        Local ids, counter-clockwise.
    flat : (n, 2) float64, hyperbolic units
        The flat layout.
    error : (k,) float64
        Relative length error of each edge of the piece.
    band, segment : int
        Where the piece lies (band and segment; tile index and 0 for a tiling).
    label : int
        The mesh's face label that most of its faces carry (tile type, ring).
    """

    number: int
    vertices: np.ndarray
    faces: np.ndarray
    flat: np.ndarray
    error: np.ndarray
    band: int = 0
    segment: int = 0
    label: int = 0
    local: dict = field(default_factory=dict, repr=False)

    def local_ids(self, mesh_vertices) -> list[int]:
        """Local ids of mesh vertices (which must be on the piece)."""
        if not self.local:
            self.local.update({int(v): i for i, v in enumerate(self.vertices)})
        return [self.local[int(v)] for v in mesh_vertices]


@dataclass(frozen=True)
class Options:
    """How to cut.

    Attributes
    ----------
    scale_mm : float, mm per hyperbolic unit
    fit_mm : (float, float), mm
        The largest piece (with its tabs) a page holds, as (short side, long side).
    strip_width : float, hyperbolic units
        Width of a band across its rows, at most.
    piece_length_mm : float or None, mm
        Longest piece along its band; None: whatever fits.
    tolerance : float
        Largest relative edge-length error allowed.
    tab_mm : float, mm
    """

    scale_mm: float
    fit_mm: tuple[float, float]
    strip_width: float = 0.3
    piece_length_mm: float | None = None
    tolerance: float = 0.02
    tab_mm: float = 6.0


def _edge_lookup(mesh) -> dict[tuple[int, int], float]:
    edges = mesh.edges
    rest = mesh.rest[mesh.spring_kind == 0]
    return {(int(a), int(b)): float(r) for (a, b), r in zip(np.sort(edges, axis=1), rest)}


def _flat_piece(mesh, faces_idx: np.ndarray, lookup) -> Piece:
    from fabkit.paper.flatten import flatten

    F = mesh.faces[faces_idx]
    verts, local = np.unique(F, return_inverse=True)
    local = local.reshape(-1, 3)
    e = np.unique(np.sort(np.concatenate([local[:, [0, 1]], local[:, [1, 2]], local[:, [2, 0]]]), axis=1), axis=0)
    g = np.sort(verts[e], axis=1)
    lengths = np.array([lookup[(int(a), int(b))] for a, b in g])
    flat, err = flatten(local, e, lengths)
    labels = mesh.face_labels[faces_idx]
    return Piece(0, verts, local, flat, err, label=int(np.bincount(labels).argmax()))


def _extent(flat: np.ndarray) -> tuple[float, float]:
    """(short, long) side of the smallest bounding rectangle over 90 directions, hyperbolic units."""
    angles = np.linspace(0.0, np.pi / 2, 46)
    best = (np.inf, np.inf)
    for a in angles:
        c, s = np.cos(a), np.sin(a)
        x = flat @ np.array([[c, -s], [s, c]])
        w, h = np.ptp(x[:, 0]), np.ptp(x[:, 1])
        if w * h < best[0] * best[1]:
            best = (min(w, h), max(w, h))
    return best


def fits(piece: Piece, options: Options) -> bool:
    """Whether the piece, with a tab's width all round, fits a page in some direction."""
    short, long = _extent(piece.flat)
    pad = 2 * options.tab_mm
    return short * options.scale_mm + pad <= options.fit_mm[0] and long * options.scale_mm + pad <= options.fit_mm[1]


def _band_pieces(mesh, kind: str, options: Options, width: float, lookup, progress) -> list[Piece]:
    from fabkit.paper.coords import band_coordinates
    from fabkit.paper.cut import band_cuts, disk_like, face_bands, row_length, segment_labels, split_components

    bands = band_coordinates(mesh, kind)
    cuts = band_cuts(bands.across, width)
    band_of_face = face_bands(bands, mesh.faces, cuts)
    pieces: list[Piece] = []
    closed = bands.period is not None
    for b in range(len(cuts) - 1):
        sel = np.flatnonzero(band_of_face == b)
        if not len(sel):
            continue
        l_in, l_out = row_length(mesh, bands, cuts[b]), row_length(mesh, bands, cuts[b + 1])
        w = cuts[b + 1] - cuts[b]
        longest = max(l_in, l_out) * options.scale_mm
        centre = disk_like(mesh.faces[sel])  # a disk's centre, or an open band
        n = 1 if centre else 2
        if not centre or not closed:
            n = max(n, int(np.ceil(abs(l_out - l_in) / max(w, 1e-12) / MAX_TURN)))
        if options.piece_length_mm is not None:
            n = max(n, int(np.ceil(longest / options.piece_length_mm)))
        n = max(n, int(np.ceil(longest / (options.fit_mm[1] + options.fit_mm[0]))))
        while True:
            progress.update(f"band {b + 1} of {len(cuts) - 1}: {n} pieces")
            seg = segment_labels(bands, mesh.faces[sel], np.zeros(len(sel), np.int64), {0: n})
            comp = split_components(mesh.faces[sel], seg)
            trial = []
            ok = True
            for c in range(int(comp.max()) + 1):
                idx = sel[comp == c]
                if not disk_like(mesh.faces[idx]):
                    ok = False
                    break
                p = _flat_piece(mesh, idx, lookup)
                p.band, p.segment = b, c
                if not fits(p, options):
                    ok = False
                    break
                trial.append(p)
            if ok:
                pieces += trial
                break
            n += 1 if n < 8 else max(1, n // 4)
            if n > 2000:
                from fabkit.errors import StageFailed

                raise StageFailed(
                    f"band {b + 1} (rows {cuts[b]:.3g} to {cuts[b + 1]:.3g}) does not fit the page in 2000 pieces at "
                    f"{options.scale_mm:g} mm per unit",
                    hint="paper.scale_mm (smaller) or paper.strip_width (narrower)",
                )
    return pieces


def _tile_pieces(mesh, options: Options, lookup, progress) -> list[Piece]:
    from fabkit.errors import StageFailed
    from fabkit.paper.cut import disk_like, split_components

    face_tile = np.asarray(mesh.info["face_tile"], dtype=np.int64)
    comp = split_components(mesh.faces, face_tile)
    pieces = []
    for c in range(int(comp.max()) + 1):
        if c % 10 == 0:
            progress.update(f"tile {c + 1} of {int(comp.max()) + 1}")
        idx = np.flatnonzero(comp == c)
        if not disk_like(mesh.faces[idx]):
            raise StageFailed(f"tile {c + 1} is not a disk of faces and cannot be laid flat")
        p = _flat_piece(mesh, idx, lookup)
        p.band, p.segment = int(face_tile[idx[0]]), 0
        if not fits(p, options):
            short, long = _extent(p.flat)
            raise StageFailed(
                f"a tile is {short * options.scale_mm:.0f} x {long * options.scale_mm:.0f} mm at {options.scale_mm:g} mm per unit, "
                f"more than a page holds with its tabs ({options.fit_mm[0]:.0f} x {options.fit_mm[1]:.0f} mm)",
                hint="paper.scale_mm (smaller) or paper.page",
            )
        pieces.append(p)
    return pieces


def make_pieces(mesh, kind: str, options: Options, progress=None):
    """Cut, flatten and seam a mesh.

    Parameters
    ----------
    mesh : IntrinsicMesh
    kind : str, the surface kind (one of :data:`fabkit.paper.coords.KINDS`)
    options : Options

    Returns
    -------
    pieces : list of Piece, numbered 1..
    seams : list of :class:`~fabkit.paper.seams.Seam` (pieces as indices into ``pieces``)
    width : float, the strip width used (hyperbolic units; None for a tiling)

    Raises
    ------
    StageFailed
        A tile does not fit the page or exceeds the tolerance; a band cannot be made to fit.
    """
    from fabkit.errors import StageFailed
    from fabkit.paper.seams import find_seams
    from fabkit.progress import NullProgress

    progress = progress or NullProgress()
    lookup = _edge_lookup(mesh)
    width = float(options.strip_width) if kind in BAND_KINDS else None
    while True:
        pieces = _band_pieces(mesh, kind, options, width, lookup, progress) if width else _tile_pieces(mesh, options, lookup, progress)
        worst = max(float(np.abs(p.error).max()) for p in pieces)
        if worst <= options.tolerance:
            break
        if width is None or width < 0.02:
            raise StageFailed(
                f"the pieces' edges are off their hyperbolic lengths by up to {100 * worst:.2f} % (tolerance "
                f"{100 * options.tolerance:g} %): {'the tiles are too large to lay flat' if width is None else 'even narrow strips'}",
                hint="paper.tolerance" if width is None else "paper.strip_width or surface.edge_length",
            )
        width *= NARROWING
    piece_of_face = np.empty(len(mesh.faces), dtype=np.int64)
    vertex_sets = []
    for i, p in enumerate(pieces):
        p.number = i + 1
        vertex_sets.append(p.vertices)
    # recover each piece's faces in the mesh by their vertex triples
    index = {tuple(sorted(f)): k for k, f in enumerate(mesh.faces.tolist())}
    for i, p in enumerate(pieces):
        for f in p.vertices[p.faces].tolist():
            piece_of_face[index[tuple(sorted(f))]] = i
    return pieces, find_seams(mesh.faces, piece_of_face), width
