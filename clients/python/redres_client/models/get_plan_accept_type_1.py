from enum import StrEnum


class GetPlanAcceptType1(StrEnum):
    APPLICATIONJSON = "application/json"
    TEXTCSV = "text/csv"
    VALUE_2 = "*/*"

    def __str__(self) -> str:
        return str(self.value)
