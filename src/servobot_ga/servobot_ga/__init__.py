"""Genetic algorithm for ServoBot co-evolution: genome, operators, loop (pure) and coordinator node."""
