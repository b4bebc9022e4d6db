"""The benchmark of issue 5: every method trained, selected and evaluated the same way (``runner``)."""
