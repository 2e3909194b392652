"""codegen: C99 plant, controller, simulation driver and build files from model.json and design.json.

``python -m codegen MODEL`` writes ``generated/<model>/c/``; ``python -m codegen.sim MODEL`` runs the scenarios
into ``build/<model>/``; ``python -m codegen.printer_bench MODEL`` compares the SymPy and CasADi backends.
"""
