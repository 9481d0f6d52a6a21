# Drivers, written only against hal/ interfaces.
