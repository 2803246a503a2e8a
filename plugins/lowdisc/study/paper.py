"""The numbers Doi, Yamaguchi and Chiba (1997, "Low Discrepancy Sequence for Computer
Graphics Applications") published, as data.

Tables 1-2: CPU seconds on an HP9000/770 (512x512, sample generation + pattern
evaluation); Table 3: the paper's discrepancy estimator; Tables 4-5: RMS error against a
jittered 256 spp reference (so jittered at 256 scores 0 by construction; pixel scale
unstated); Table 6: GFSR read from a ~32 KB table. Rows are keyed by the paper's names;
``SAMPLER_OF`` maps them to the study's sampler labels.
"""

SPP = (16, 64, 256)
METHODS = ("Sobol", "GFSR", "Good Lattice Points", "Hammersley", "rand()", "Jittered")
SAMPLER_OF = {"Sobol": "sobol-none", "GFSR": "gfsr-none", "Good Lattice Points": "lattice-none",
              "Hammersley": "hammersley-none", "rand()": "independent", "Jittered": "stratified"}

TIME = {  # Tables 1 and 2, CPU seconds
    "diagonal_grid": {
        "Sobol": (29.60, 117.77, 470.07), "GFSR": (84.12, 348.82, 1445.78),
        "Good Lattice Points": (34.92, 138.88, 555.27), "Hammersley": (48.82, 193.94, 773.92),
        "rand()": (43.56, 173.43, 693.82), "Jittered": (82.67, 327.87, 1308.39)},
    "zoneplate": {
        "Sobol": (7.95, 31.08, 123.49), "GFSR": (62.45, 258.95, 1080.48),
        "Good Lattice Points": (13.41, 52.91, 210.78), "Hammersley": (33.95, 220.47, 1223.81),
        "rand()": (22.05, 101.43, 349.52), "Jittered": (27.25, 107.89, 428.11)},
}

DISCREPANCY = {  # Table 3, the paper's estimator averaged over 256 x 256 evaluations
    "Sobol": (0.027519, 0.007785, 0.002139), "GFSR": (0.027524, 0.007887, 0.002575),
    "Good Lattice Points": (0.042400, 0.011252, 0.003330),
    "Hammersley": (0.043744, 0.013054, 0.003513), "rand()": (0.087642, 0.060689, 0.053967),
    "Jittered": (0.041541, 0.015237, 0.005717),
}

RMS = {  # Tables 4 and 5, RMS error against jittered 256 spp
    "diagonal_grid": {
        "Sobol": (0.045855, 0.020917, 0.008507), "GFSR": (0.037369, 0.012186, 0.005494),
        "Good Lattice Points": (0.051985, 0.023824, 0.013595),
        "Hammersley": (0.046697, 0.019056, 0.008477), "rand()": (0.067935, 0.034250, 0.017520),
        "Jittered": (0.036483, 0.013496, 0.000000)},
    "zoneplate": {
        "Sobol": (2.687021, 0.814257, 0.521840), "GFSR": (2.778503, 0.543694, 0.317586),
        "Good Lattice Points": (3.417050, 0.666778, 0.355223),
        "Hammersley": (6.493344, 2.045505, 0.697995), "rand()": (12.397014, 6.184552, 3.117691),
        "Jittered": (4.009379, 1.069483, 0.000000)},
}

TABLE6_GFSR = {"diagonal_grid": (27.75, 110.35, 440.71), "zoneplate": (5.92, 23.02, 91.32)}
