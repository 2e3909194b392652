"""The shipped example models (installed as ``underact.models``): each ``<name>.py`` or ``<name>/`` here is one.

The repository is a project folder, and this is its ``models/``. Models are never imported from here by this
package name: :mod:`underact.derive.registry` finds them by file, as it finds a user's.
"""
