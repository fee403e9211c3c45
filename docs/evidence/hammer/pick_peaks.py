import csv, sys
# Peaks of -Im H (quadrature picking) and of the accelerance on the CSV's 1 Hz grid rows only,
# as an analyser's even grid would give them; peaks above 1e-6 (quadrature, which falls as 1/f^2) or 1e-3 (accelerance) of the strongest.
rows = [r for r in csv.DictReader(open(sys.argv[1])) if float(r['frequency_hz']) == round(float(r['frequency_hz']))]
f = [float(r['frequency_hz']) for r in rows]
for column, sign, floor in (('imag_m_per_n', -1.0, 1e-6), ('accelerance_m_per_s2_per_n', 1.0, 1e-3)):
    v = [sign * float(r[column]) for r in rows]
    top = max(v)
    peaks = [f[i] for i in range(1, len(v) - 1) if v[i] > v[i - 1] and v[i] >= v[i + 1] and v[i] > floor * top]
    print(column, peaks)
