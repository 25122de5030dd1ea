"""The browser studio (viser). Holds handles, not physics: everything it shows comes from the core."""
