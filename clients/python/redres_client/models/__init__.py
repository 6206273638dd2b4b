"""Contains all the data models used in inputs/outputs"""

from .accepted import Accepted
from .actuator_spec import ActuatorSpec
from .approval import Approval
from .approval_request import ApprovalRequest
from .candidate import Candidate
from .carriage_body_spec import CarriageBodySpec
from .carriage_samples import CarriageSamples
from .carriage_spec import CarriageSpec
from .chain_spec import ChainSpec
from .current_check import CurrentCheck
from .ddp_options import DdpOptions
from .direct_global_options import DirectGlobalOptions
from .drive_samples import DriveSamples
from .estimate import Estimate
from .evaluate_request import EvaluateRequest
from .execution import Execution
from .execution_event import ExecutionEvent
from .execution_list import ExecutionList
from .execution_report import ExecutionReport
from .execution_start import ExecutionStart
from .execution_status import ExecutionStatus
from .get_plan_accept_type_1 import GetPlanAcceptType1
from .grid_design import GridDesign
from .health import Health
from .health_checks import HealthChecks
from .identifiability import Identifiability
from .identification import Identification
from .identify_record import IdentifyRecord
from .identify_request import IdentifyRequest
from .job import Job
from .job_error import JobError
from .job_list import JobList
from .job_status import JobStatus
from .latin_hypercube_design import LatinHypercubeDesign
from .lease import Lease
from .lease_request import LeaseRequest
from .link_spec import LinkSpec
from .local_options import LocalOptions
from .metric_summary import MetricSummary
from .metric_traces import MetricTraces
from .plan import Plan
from .platform_spec import PlatformSpec
from .problem import Problem
from .quintic_carriage import QuinticCarriage
from .record_fit import RecordFit
from .robot_spec import RobotSpec
from .settings import Settings
from .solver_report import SolverReport
from .solver_status import SolverStatus
from .stage_report import StageReport
from .start_request import StartRequest
from .strategy import Strategy
from .study import Study
from .study_accepted import StudyAccepted
from .study_list import StudyList
from .study_progress import StudyProgress
from .study_progress_by_status import StudyProgressByStatus
from .study_results import StudyResults
from .study_results_format import StudyResultsFormat
from .study_row import StudyRow
from .study_status import StudyStatus
from .submit_job import SubmitJob
from .submit_study import SubmitStudy
from .task_samples import TaskSamples
from .task_spec import TaskSpec
from .token_role import TokenRole
from .violation import Violation
from .violation_kind import ViolationKind
from .waypoint import Waypoint
from .weight_design_type_0 import WeightDesignType0
from .weight_design_type_1 import WeightDesignType1
from .weight_ranges import WeightRanges
from .weights import Weights
from .whoami import Whoami

__all__ = (
    "Accepted",
    "ActuatorSpec",
    "Approval",
    "ApprovalRequest",
    "Candidate",
    "CarriageBodySpec",
    "CarriageSamples",
    "CarriageSpec",
    "ChainSpec",
    "CurrentCheck",
    "DdpOptions",
    "DirectGlobalOptions",
    "DriveSamples",
    "Estimate",
    "EvaluateRequest",
    "Execution",
    "ExecutionEvent",
    "ExecutionList",
    "ExecutionReport",
    "ExecutionStart",
    "ExecutionStatus",
    "GetPlanAcceptType1",
    "GridDesign",
    "Health",
    "HealthChecks",
    "Identifiability",
    "Identification",
    "IdentifyRecord",
    "IdentifyRequest",
    "Job",
    "JobError",
    "JobList",
    "JobStatus",
    "LatinHypercubeDesign",
    "Lease",
    "LeaseRequest",
    "LinkSpec",
    "LocalOptions",
    "MetricSummary",
    "MetricTraces",
    "Plan",
    "PlatformSpec",
    "Problem",
    "QuinticCarriage",
    "RecordFit",
    "RobotSpec",
    "Settings",
    "SolverReport",
    "SolverStatus",
    "StageReport",
    "StartRequest",
    "Strategy",
    "Study",
    "StudyAccepted",
    "StudyList",
    "StudyProgress",
    "StudyProgressByStatus",
    "StudyResults",
    "StudyResultsFormat",
    "StudyRow",
    "StudyStatus",
    "SubmitJob",
    "SubmitStudy",
    "TaskSamples",
    "TaskSpec",
    "TokenRole",
    "Violation",
    "ViolationKind",
    "Waypoint",
    "WeightDesignType0",
    "WeightDesignType1",
    "WeightRanges",
    "Weights",
    "Whoami",
)
