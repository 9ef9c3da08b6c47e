# shellcheck shell=bash
# Sourced by the timing scripts: median VALUES... prints the middle value (the lower middle of
# an even count), so that a run's figure is not its luckiest or unluckiest repetition.
median() { printf '%s\n' "$@" | sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
