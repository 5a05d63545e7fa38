"""hhc.controllers: control laws."""
