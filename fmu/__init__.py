"""FMI 2.0 export: Co-Simulation and Model Exchange FMUs of a model's plant and closed loop from its generated C.

``python -m underact.fmu MODEL…`` (``make fmu``) reads ``generated/<model>/`` (model.json, design.json, c/) and writes
``build/<model>/fmu/<model>_<role>.fmu`` for each role of :mod:`underact.fmu.spec`.
"""
