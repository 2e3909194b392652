"""The simulation stage: runs the compiled closed loops of each model, writes CSV, metrics and figures.

``python -m underact.sim MODEL`` builds the generated driver, runs the model's scenarios and writes ``build/<model>/``.
"""
