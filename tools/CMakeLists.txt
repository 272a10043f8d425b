# Host programs. They may use exceptions and the ordinary standard library.
