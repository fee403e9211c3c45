# A measured-looking accelerance from `evovox modes --frf` output: the rows at whole hertz (an
# analyser's even grid), the receptance times -omega^2, and 1 % complex Gaussian noise on every
# point (the rms of |noise| / |value|), seeded so the evidence can be made again.
# python3 noisy_accelerance.py hammer.csv accelerance-noisy.csv [seed]
import csv, math, random, sys
random.seed(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
sigma = 0.01 / math.sqrt(2.0)
with open(sys.argv[2], 'w') as out:
    out.write('frequency_hz,real_m_per_s2_per_n,imag_m_per_s2_per_n\n')
    for r in csv.DictReader(open(sys.argv[1])):
        f = float(r['frequency_hz'])
        if f != round(f) or f == 0.0:
            continue
        w2 = (2.0 * math.pi * f) ** 2
        h = complex(float(r['real_m_per_n']), float(r['imag_m_per_n'])) * -w2
        h *= complex(1.0 + random.gauss(0.0, sigma), random.gauss(0.0, sigma))
        out.write('%.0f,%.10e,%.10e\n' % (f, h.real, h.imag))
