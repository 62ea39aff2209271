#!/usr/bin/env python3
"""Reference values of three.js r187's tone curves for tests/shading_cli.rs.

A transcription, in double precision, of `ACESFilmicToneMapping`, `NeutralToneMapping`,
`AgXToneMapping` and `LinearToneMapping` from three.js r187's
`src/renderers/shaders/ShaderChunk/tonemapping_pars_fragment.glsl.js` (GLSL `mat3(a, b, c)`
takes columns, as here), plus puppetry's default Narkowicz curve. Prints the Rust table the
test pastes: for each input (linear sRGB radiance after exposure) the curve's linear output.
Run: python3 tools/tone-curves/reference.py
"""


def mul(cols, v):
    return [sum(cols[j][i] * v[j] for j in range(3)) for i in range(3)]


def sat(v):
    return [min(1.0, max(0.0, x)) for x in v]


def narkowicz(c):
    return sat([(x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14) for x in c])


def aces(c):
    to_ap1 = [[0.59719, 0.07600, 0.02840], [0.35458, 0.90834, 0.13383], [0.04823, 0.01566, 0.83777]]
    from_ap1 = [[1.60475, -0.10208, -0.00327], [-0.53108, 1.10813, -0.07276], [-0.07367, -0.00605, 1.07602]]
    v = mul(to_ap1, [x / 0.6 for x in c])
    v = [(x * (x + 0.0245786) - 0.000090537) / (x * (0.983729 * x + 0.4329510) + 0.238081) for x in v]
    return sat(mul(from_ap1, v))


def neutral(c):
    start, desat = 0.8 - 0.04, 0.15
    x = min(c)
    offset = x - 6.25 * x * x if x < 0.08 else 0.04
    c = [v - offset for v in c]
    peak = max(c)
    if peak < start:
        return c
    d = 1.0 - start
    new_peak = 1.0 - d * d / (peak + d - start)
    c = [v * new_peak / peak for v in c]
    g = 1.0 - 1.0 / (desat * (peak - new_peak) + 1.0)
    return [v + (new_peak - v) * g for v in c]


def agx(c):
    import math
    srgb_to_2020 = [[0.6274, 0.0691, 0.0164], [0.3293, 0.9195, 0.0880], [0.0433, 0.0113, 0.8956]]
    rec2020_to_srgb = [[1.6605, -0.1246, -0.0182], [-0.5876, 1.1329, -0.1006], [-0.0728, -0.0083, 1.1187]]
    inset = [[0.856627153315983, 0.137318972929847, 0.11189821299995],
             [0.0951212405381588, 0.761241990602591, 0.0767994186031903],
             [0.0482516061458583, 0.101439036467562, 0.811302368396859]]
    outset = [[1.1271005818144368, -0.1413297634984383, -0.14132976349843826],
              [-0.11060664309660323, 1.157823702216272, -0.11060664309660294],
              [-0.016493938717834573, -0.016493938717834257, 1.2519364065950405]]
    lo, hi = -12.47393, 4.026069
    v = mul(inset, mul(srgb_to_2020, c))
    v = [min(1.0, max(0.0, (math.log2(max(x, 1e-10)) - lo) / (hi - lo))) for x in v]
    v = [15.5 * x**6 - 40.14 * x**5 + 31.96 * x**4 - 6.868 * x**3 + 0.4298 * x**2 + 0.1191 * x - 0.00232
         for x in v]
    v = [max(0.0, x) ** 2.2 for x in mul(outset, v)]
    return sat(mul(rec2020_to_srgb, v))


def linear(c):
    return sat(c)


INPUTS = [[0.18, 0.18, 0.18], [1.0, 1.0, 1.0], [0.05, 0.05, 0.05], [1.0, 0.6, 0.25],
          [4.0, 2.4, 1.0], [0.3, 0.1, 0.02], [12.0, 12.0, 12.0]]

if __name__ == "__main__":
    for name, f in [("narkowicz", narkowicz), ("aces", aces), ("neutral", neutral), ("agx", agx),
                    ("none", linear)]:
        for c in INPUTS:
            out = f(c)
            print(f'    ("{name}", [{", ".join(repr(x) for x in c)}], [{", ".join(f"{x:.9f}" for x in out)}]),')
