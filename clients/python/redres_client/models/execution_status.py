from enum import StrEnum


class ExecutionStatus(StrEnum):
    ABORTED = "aborted"
    COMPLETED = "completed"
    FAILED = "failed"
    RUNNING = "running"

    def __str__(self) -> str:
        return str(self.value)
