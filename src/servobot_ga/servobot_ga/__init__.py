"""Genetic algorithm for ServoBot co-evolution: genome, operators, loop, coordinator node."""
