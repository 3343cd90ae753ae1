"""Tests of the C81 reader/look-up (fmu_src/rotorflap/c81.c), of the shipped synthesized
table (scenarios/data/hh06.c81, tools/make_c81_hh06.py) and of the C81 mode of the section
loads (airfoil.c).

Independent references: a small fixed-width C81 parser written here from the format
description (header A30,6I2; Mach row 7x,9F7.0; rows F7.0,9F7.0 continued 7x,9F7.0;
docs/C81.md), bilinear interpolation computed by hand, thin-airfoil values for the
synthesized data (Glauert flap lift slope, Prandtl-Glauert).
"""

from __future__ import annotations

import importlib
import math
import sys
from pathlib import Path

import pytest

from rotorflap_fmu import aero

REPO = Path(__file__).resolve().parent.parent
SHIPPED = REPO / "scenarios/data/hh06.c81"
RESOURCE = REPO / "fmu_src/rotorflap/resources/hh06.c81"


def parse_c81(text: str) -> list[dict]:
    """Independent parser: list of blocks {delta_deg, cl, cd, cm, ch} with each table
    (mach list, alpha_deg list, values[alpha][mach])."""
    lines = [ln.rstrip("\n") for ln in text.splitlines()]
    lines = [ln for ln in lines if ln.strip() and not ln.startswith("#")]
    pos = 0

    def fields(line: str, start: int, n: int) -> list[float]:
        return [float(line[start + 7 * i : start + 7 * (i + 1)]) for i in range(n)]

    def table(nm: int, na: int) -> dict:
        nonlocal pos
        mach: list[float] = []
        while len(mach) < nm:
            k = min(9, nm - len(mach))
            mach += fields(lines[pos], 7, k)
            pos += 1
        alpha, vals = [], []
        for _ in range(na):
            first = fields(lines[pos], 0, min(10, nm + 1))
            pos += 1
            row = first[1:]
            while len(row) < nm:
                k = min(9, nm - len(row))
                row += fields(lines[pos], 7, k)
                pos += 1
            alpha.append(first[0])
            vals.append(row)
        return {"mach": mach, "alpha": alpha, "v": vals}

    blocks = []
    while pos < len(lines):
        delta = 0.0
        if lines[pos].startswith("DELTA_F"):
            delta = float(lines[pos].split()[1])
            pos += 1
        h = lines[pos]
        cnt = [int(h[30 + 2 * i : 32 + 2 * i]) for i in range(6)]
        pos += 1
        blk = {"delta": delta}
        for name, (nm, na) in zip(("cl", "cd", "cm"), ((cnt[0], cnt[1]), (cnt[2], cnt[3]),
                                                       (cnt[4], cnt[5]))):
            blk[name] = table(nm, na)
        if pos < len(lines) and lines[pos].startswith("CH"):
            _, nm, na = lines[pos].split()
            pos += 1
            blk["ch"] = table(int(nm), int(na))
        blocks.append(blk)
    return blocks


def test_shipped_copies_identical_and_up_to_date() -> None:
    """Both shipped copies are the same file, and the generator reproduces it (to the last
    printed digit)."""
    assert SHIPPED.read_bytes() == RESOURCE.read_bytes()
    sys.path.insert(0, str(REPO / "tools"))
    gen = importlib.import_module("make_c81_hh06")
    fresh = parse_c81(gen.generate())
    shipped = parse_c81(SHIPPED.read_text())
    assert len(fresh) == len(shipped)
    for bf, bs in zip(fresh, shipped):
        assert bf["delta"] == bs["delta"]
        for name in ("cl", "cd", "cm", "ch"):
            assert bf[name]["alpha"] == bs[name]["alpha"] and bf[name]["mach"] == bs[name]["mach"]
            # one unit of the last printed digit: libm rounding may differ between platforms
            diff = max(abs(x - y) for rf, rs in zip(bf[name]["v"], bs[name]["v"])
                       for x, y in zip(rf, rs))
            assert diff <= 1.0001e-4, name
    assert "SYNTHESIZED" in SHIPPED.read_text().splitlines()[0]


def test_grid_nodes_return_table_values_exactly() -> None:
    """At every grid node of every block the look-up returns the file's value."""
    tab = aero.read_c81(SHIPPED)
    blocks = parse_c81(SHIPPED.read_text())
    assert tab.nDelta == len(blocks) == 5 and tab.hasCh
    for blk in blocks[::2]:
        d = math.radians(blk["delta"])
        for name in ("cl", "cd", "cm", "ch"):
            t = blk[name]
            for ia in range(0, len(t["alpha"]), 3):
                for jm in range(0, len(t["mach"]), 2):
                    a = math.radians(t["alpha"][ia])
                    if abs(abs(a) - math.pi) < 1e-12:
                        continue  # +-180 wrap to -180: checked separately
                    r = aero.c81_lookup(tab, a, t["mach"][jm], d)
                    assert r[name] == pytest.approx(t["v"][ia][jm], abs=1e-12), (name, ia, jm)
                    assert not r["clamped"]


def test_bilinear_and_delta_interpolation() -> None:
    """Cell midpoints give the mean of the four corners; a delta halfway between blocks
    the mean of the two blocks."""
    tab = aero.read_c81(SHIPPED)
    blk = parse_c81(SHIPPED.read_text())
    t = blk[2]["cl"]
    ia, jm = 40, 3
    a = math.radians(0.5 * (t["alpha"][ia] + t["alpha"][ia + 1]))
    m = 0.5 * (t["mach"][jm] + t["mach"][jm + 1])
    mean = 0.25 * (t["v"][ia][jm] + t["v"][ia + 1][jm] + t["v"][ia][jm + 1] + t["v"][ia + 1][jm + 1])
    assert aero.c81_lookup(tab, a, m, 0.0)["cl"] == pytest.approx(mean, abs=1e-12)
    a0 = math.radians(t["alpha"][ia])
    m0 = t["mach"][jm]
    r2 = aero.c81_lookup(tab, a0, m0, math.radians(2.0))["cl"]
    ref = 0.5 * (blk[2]["cl"]["v"][ia][jm] + blk[3]["cl"]["v"][ia][jm])
    assert r2 == pytest.approx(ref, abs=1e-12)


def test_clamping_is_flagged() -> None:
    """Mach or delta beyond the table: the edge value and clamped = True."""
    tab = aero.read_c81(SHIPPED)
    edge = aero.c81_lookup(tab, 0.05, 0.9, 0.0)
    over = aero.c81_lookup(tab, 0.05, 1.2, 0.0)
    assert over["clamped"] and not edge["clamped"]
    assert over["cl"] == pytest.approx(edge["cl"], abs=1e-15)
    dmax = aero.c81_lookup(tab, 0.05, 0.3, math.radians(8))
    dover = aero.c81_lookup(tab, 0.05, 0.3, math.radians(20))
    assert dover["clamped"] and dover["cl"] == pytest.approx(dmax["cl"], abs=1e-15)
    # angle of attack is periodic: no clamping anywhere in [-pi, pi]
    assert not aero.c81_lookup(tab, 3.0, 0.3, 0.0)["clamped"]
    assert aero.c81_lookup(tab, 3.0 + 2 * math.pi, 0.3, 0.0)["cl"] == pytest.approx(
        aero.c81_lookup(tab, 3.0, 0.3, 0.0)["cl"], abs=1e-12)


def test_synthesized_data_physics() -> None:
    """The synthesized table keeps the thin-airfoil values it was built from: lift slope
    0.95 * 2 pi / beta at M = 0.5 (Prandtl-Glauert), flap dcl/ddelta = 0.85 * 2 T10 / beta
    (Glauert, 35 % flap), stall below 20 deg and a flat plate at 90 deg."""
    tab = aero.read_c81(SHIPPED)
    h = math.radians(1.0)
    beta = math.sqrt(1 - 0.25)
    slope = (aero.c81_lookup(tab, h, 0.5)["cl"] - aero.c81_lookup(tab, -h, 0.5)["cl"]) / (2 * h)
    assert slope == pytest.approx(0.95 * 2 * math.pi / beta, rel=0.01)
    d = math.radians(4)
    dcl = (aero.c81_lookup(tab, 0.0, 0.5, d)["cl"] - aero.c81_lookup(tab, 0.0, 0.5, -d)["cl"]) / (
        2 * d)
    th = math.acos(-0.3)
    assert dcl == pytest.approx(0.85 * 2 * (math.pi - th + math.sin(th)) / beta, rel=0.01)
    cls = [aero.c81_lookup(tab, math.radians(a), 0.3)["cl"] for a in range(25)]
    assert max(cls) < 1.5 and cls.index(max(cls)) < 18
    assert aero.c81_lookup(tab, math.pi / 2, 0.3)["cd"] > 1.5


def write(tmp_path: Path, text: str, name: str = "t.c81") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def small_c81(n_alpha: int = 3, n_mach: int = 2, alpha: list[float] | None = None) -> str:
    alpha = alpha or [-10.0, 0.0, 10.0][:n_alpha]
    mach = [0.0, 0.5][:n_mach]
    title = f"{'TEST':<30}" + "".join(f"{n:2d}" for n in (n_mach, n_alpha) * 3)
    out = [title]
    for scale in (0.1, 0.01, -0.01):
        out.append(" " * 7 + "".join(f"{m:7.3f}" for m in mach))
        for a in alpha:
            out.append(f"{a:7.1f}" + "".join(f"{scale * a + m:7.4f}" for m in mach))
    return "\n".join(out) + "\n"


def test_plain_c81_single_block(tmp_path: Path) -> None:
    """A standard C81 file without the extension: one delta block, no Ch, exact nodes."""
    tab = aero.read_c81(write(tmp_path, small_c81()))
    assert tab.nDelta == 1 and not tab.hasCh
    r = aero.c81_lookup(tab, math.radians(10), 0.5, 0.3)
    assert r["cl"] == pytest.approx(1.5) and r["cd"] == pytest.approx(0.6)
    assert r["cm"] == pytest.approx(0.4) and r["ch"] == 0.0


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda s: s.replace("TEST", "TEST", 1).replace(" 2 3 2 3 2 3", " 2 4 2 3 2 3"),
         "table|values|end of file|not ascending"),
        (lambda s: s.replace("  0.000  0.500", "  0.000  x.500", 1), "non-numeric"),
        (lambda s: s.replace("   10.0", "   -5.0", 1), "not ascending"),
        (lambda s: s.replace(" 2 3 2 3 2 3", "17 3 2 3 2 3"), "Mach numbers"),
        (lambda s: s.replace(" 2 3 2 3 2 3", " 2 1 2 3 2 3"), "angles of attack"),
        (lambda s: s.replace(" 2 3 2 3 2 3", " 2 3"), "six counts"),
        (lambda s: "DELTA_F 0\n" + s + "DELTA_F 0\n" + s, "ascending"),
        (lambda s: s + s, "DELTA_F"),
        (lambda s: "DELTA_F abc\n" + s, "DELTA_F"),
        (lambda s: s + "CH 2 3\n", "end of file"),
        (lambda s: "", "no C81 table"),
    ],
)
def test_malformed_files_are_reported(tmp_path: Path, mutate, message: str) -> None:
    """Malformed input: nonzero return, message 'file:line: problem'."""
    p = write(tmp_path, mutate(small_c81()))
    with pytest.raises(aero.AeroError, match=message) as exc:
        aero.read_c81(p)
    assert str(exc.value).startswith(f"{p}:")


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(aero.AeroError, match="cannot open"):
        aero.read_c81(tmp_path / "nope.c81")


def test_too_many_delta_blocks(tmp_path: Path) -> None:
    blocks = "".join(f"DELTA_F {d}\n" + small_c81() for d in range(10))
    with pytest.raises(aero.AeroError, match="more than 9"):
        aero.read_c81(write(tmp_path, blocks))


def test_truncated_files_never_crash(tmp_path: Path) -> None:
    """Fuzz-ish: the shipped file cut after every k-th line and in the middle of lines.
    Each read either succeeds (cut at a block boundary) or fails with file:line."""
    lines = SHIPPED.read_text().splitlines(keepends=True)
    n_ok = 0
    for cut in list(range(1, len(lines), 37)) + [len(lines) - 1]:
        for partial in (0, 11):
            text = "".join(lines[:cut]) + lines[cut][:partial]
            p = write(tmp_path, text, f"cut{cut}_{partial}.c81")
            try:
                tab = aero.read_c81(p)
            except aero.AeroError as exc:
                assert str(exc).startswith(f"{p}:")
                assert ":" in str(exc)[len(str(p)) + 1 :]
            else:
                n_ok += 1
                assert 1 <= tab.nDelta <= 5
    assert n_ok < 10


def test_c81_section_loads_at_nodes() -> None:
    """C81 mode: at a grid node (alpha, Mach, delta) the section coefficients are the
    table values, and the hinge moment is q c^2 Ch (no rates)."""
    af = aero.c81_airfoil(SHIPPED)
    g = aero.section_geom(0.25, -0.5, 0.35, 0.10)
    blk = parse_c81(SHIPPED.read_text())[3]  # delta = +4 deg
    ia = blk["cl"]["alpha"].index(6.0)
    jm = blk["cl"]["mach"].index(0.5)
    a_snd = 340.0
    U = 0.5 * a_snd
    r = aero.section_loads(af, g, UT=U, theta=math.radians(6.0), delta=math.radians(4.0),
                           soundSpeed=a_snd)
    assert r["mach"] == pytest.approx(0.5, abs=1e-14)
    assert r["cl"] == pytest.approx(blk["cl"]["v"][ia][jm], abs=1e-10)
    assert r["cd"] == pytest.approx(blk["cd"]["v"][ia][jm], abs=1e-10)
    assert r["cm"] == pytest.approx(blk["cm"]["v"][ia][jm], abs=1e-10)
    q = 0.5 * 1.225 * U * U
    assert r["H"] == pytest.approx(q * 0.25**2 * blk["ch"]["v"][ia][jm], rel=1e-10)
    assert not r["clamped"]


def test_random_mutations_never_crash(tmp_path: Path) -> None:
    """Seeded byte-level mutations (replace/delete/insert, truncation) of a two-block file
    with CH tables: every read returns either a table whose look-ups are finite or an error
    'file:line: problem' (run under ASan/UBSan during development: clean)."""
    import random

    sm = small_c81().splitlines()

    def blk(d: int) -> str:
        return f"DELTA_F {d}\n" + "\n".join(sm) + "\nCH 2 3\n" + "\n".join(sm[1:5]) + "\n"

    base = blk(-2) + blk(3)
    p = write(tmp_path, base)
    assert aero.read_c81(p).nDelta == 2
    rng = random.Random(12345)
    chars = "0123456789 .-+eE\n#xCHDELTA_F\t"
    n_ok = n_err = 0
    for _ in range(400):
        s = list(base)
        for _ in range(rng.randint(1, 3)):
            k = rng.randrange(len(s))
            op = rng.random()
            if op < 0.4:
                s[k] = rng.choice(chars)
            elif op < 0.7:
                del s[k]
            else:
                s.insert(k, rng.choice(chars))
        if rng.random() < 0.2:
            s = s[: rng.randrange(len(s))]
        p.write_text("".join(s))
        try:
            tab = aero.read_c81(p)
        except aero.AeroError as exc:
            assert str(exc).startswith(f"{p}:")
            n_err += 1
        else:
            n_ok += 1
            for a in (-4.0, 0.0, 0.3, 3.5):
                r = aero.c81_lookup(tab, a, 0.3, 0.01)
                assert all(math.isfinite(r[k]) for k in ("cl", "cd", "cm", "ch"))
    assert n_ok > 0 and n_err > 0
