"""The paper's placing protocol in simulation (Tables II and III): ``protocol`` (trials, running
them on a backend), ``statistics`` (per object and method), ``report`` (Markdown beside the
paper's figures, ``paper``), ``plot`` (the PNG)."""
