"""The studio's panels, one module per tab of the control panel, each built into one browser tab's GUI.

``verdict`` is the always-visible strip above the tabs; ``thrusters``, ``hull``, ``analysis``,
``simulate``, ``compare``, ``optimise`` and ``files`` are the tabs (``export`` is the download menu of
the Files tab). A panel holds handles and calls the studio; the numbers come from the core.
"""
