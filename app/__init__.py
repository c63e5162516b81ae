"""ICSKM Studio: the desktop front end (PySide6 + pyvistaqt) over icskm_core."""
