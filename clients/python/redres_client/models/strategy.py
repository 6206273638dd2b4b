from enum import StrEnum


class Strategy(StrEnum):
    AUTO = "auto"
    DIRECT_GLOBAL = "direct_global"
    EXCITATION = "excitation"
    LOCAL = "local"
    NON_REDUNDANT = "non_redundant"
    TWO_STAGE = "two_stage"

    def __str__(self) -> str:
        return str(self.value)
