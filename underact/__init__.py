"""underact: the whole toolchain on a project folder: ``underact pipeline MODEL`` (:mod:`underact.commands`)."""
