"""The ground floor under every stage: the error root, printing, project paths, artefacts and golden diffs."""
