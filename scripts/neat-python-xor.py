#!/usr/bin/env python3
"""The reference measurement beside examples/ex8_neat_xor: neat-python's own XOR example
(its examples/xor/config-feedforward: population 150, its fitness 4 - sum of squared errors, its
threshold 3.9), one run per seed, at most --generations generations. neat-python is not part of
evovox and not a Debian package: give the path of a checkout (it is pure Python).

For each seed it records the generation (0 = the initial population) and the count of networks
evaluated when some genome first puts all four cases on the right side of 0.5 (the NEAT paper's
criterion, which ex8_neat_xor uses), the generation at which neat-python's threshold stops the run,
and the winner's hidden nodes and enabled connections. docs/validation.md has the figures.

    python3 scripts/neat-python-xor.py NEAT_PYTHON_CHECKOUT --seeds 1-100 --csv neat-python.csv
"""
import argparse
import csv
import os
import sys
import time

XOR_INPUTS = [(0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0)]
XOR_TARGETS = [0.0, 1.0, 1.0, 0.0]


def one_run(neat, config_path, seed, generations):
    config = neat.Config(neat.DefaultGenome, neat.DefaultReproduction, neat.DefaultSpeciesSet,
                         neat.DefaultStagnation, config_path)
    state = {'generation': 0, 'evaluations': 0, 'correct': None, 'evaluations_correct': None}

    def eval_genomes(genomes, cfg):
        for _, genome in genomes:
            net = neat.nn.FeedForwardNetwork.create(genome, cfg)
            outputs = [net.activate(x)[0] for x in XOR_INPUTS]
            genome.fitness = 4.0 - sum((o - t) ** 2 for o, t in zip(outputs, XOR_TARGETS))
            state['evaluations'] += 1
            if state['correct'] is None and all((o > 0.5) == (t > 0.5) for o, t in zip(outputs, XOR_TARGETS)):
                state['correct'] = state['generation']
                state['evaluations_correct'] = state['evaluations']
        state['generation'] += 1

    population = neat.Population(config, seed=seed)
    start = time.time()
    try:
        winner = population.run(eval_genomes, generations)
    except neat.CompleteExtinctionException:
        winner = None
    seconds = time.time() - start
    solved = winner is not None and winner.fitness is not None and winner.fitness >= config.fitness_threshold
    outputs = set(config.genome_config.output_keys)
    return {
        'seed': seed,
        'generation_correct': '' if state['correct'] is None else state['correct'],
        'generation_threshold': state['generation'] - 1 if solved else '',
        'evaluations_correct': '' if state['evaluations_correct'] is None else state['evaluations_correct'],
        'evaluations_threshold': state['evaluations'] if solved else '',
        'hidden_nodes': len([k for k in winner.nodes if k not in outputs]) if solved else '',
        'enabled_connections': len([c for c in winner.connections.values() if c.enabled]) if solved else '',
        'seconds': f'{seconds:.2f}',
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('checkout', help='a neat-python source tree (the folder holding neat/ and examples/)')
    parser.add_argument('--seeds', default='1-100', help='FIRST-LAST (default 1-100)')
    parser.add_argument('--generations', type=int, default=300)
    parser.add_argument('--csv', required=True)
    args = parser.parse_args()
    config_path = os.path.join(args.checkout, 'examples', 'xor', 'config-feedforward')
    if not os.path.isfile(config_path):
        sys.exit(f'neat-python-xor: {config_path} not found (give the path of a neat-python checkout)')
    sys.path.insert(0, args.checkout)
    import neat  # noqa: E402 (the checkout given on the command line)
    first, last = (int(v) for v in args.seeds.split('-'))
    with open(args.csv, 'w', newline='') as f:
        writer = None
        for seed in range(first, last + 1):
            row = one_run(neat, config_path, seed, args.generations)
            if writer is None:
                writer = csv.DictWriter(f, fieldnames=list(row))
                writer.writeheader()
            writer.writerow(row)
            f.flush()
            print(seed, row['generation_correct'], row['generation_threshold'], flush=True)


if __name__ == '__main__':
    main()
