"""Everything that touches OpenCASCADE (OCP) or cadquery; nothing outside imports OCP."""
