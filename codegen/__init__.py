"""codegen: C99 plant, controller, simulation driver and build files from model.json and design.json.

``python -m underact.codegen MODEL`` writes ``generated/<model>/c/``; ``python -m underact.sim.run MODEL`` runs the
scenarios
into ``build/<model>/``; ``python -m underact.bench.printer_bench MODEL`` compares the SymPy and CasADi backends.
"""
