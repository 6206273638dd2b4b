from enum import StrEnum


class ViolationKind(StrEnum):
    ACCELERATION_LIMIT = "acceleration_limit"
    CURRENT_CONTINUOUS = "current_continuous"
    CURRENT_PEAK = "current_peak"
    PARALLEL_SINGULARITY = "parallel_singularity"
    RATE_LIMIT = "rate_limit"
    SERIAL_SINGULARITY = "serial_singularity"
    UNREACHABLE = "unreachable"
    ZETA_LIMIT = "zeta_limit"

    def __str__(self) -> str:
        return str(self.value)
