"""granlab report: the plots of a run and a sweep as the report draws them, and one self-contained
HTML page."""
