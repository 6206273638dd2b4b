from enum import StrEnum


class CurrentCheck(StrEnum):
    MECHANISM = "mechanism"
    TOTAL = "total"

    def __str__(self) -> str:
        return str(self.value)
