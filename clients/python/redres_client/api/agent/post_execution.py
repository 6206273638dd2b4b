from http import HTTPStatus
from typing import Any
from urllib.parse import quote

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.execution import Execution
from ...models.execution_report import ExecutionReport
from ...models.problem import Problem
from ...types import Response


def _get_kwargs(
    id: str,
    *,
    body: ExecutionReport,
) -> dict[str, Any]:
    headers: dict[str, Any] = {}

    _kwargs: dict[str, Any] = {
        "method": "post",
        "url": "/v1/jobs/{id}/executions".format(
            id=quote(str(id), safe=""),
        ),
    }

    _kwargs["json"] = body.to_dict()

    headers["Content-Type"] = "application/json"

    _kwargs["headers"] = headers
    return _kwargs


def _parse_response(*, client: AuthenticatedClient | Client, response: httpx.Response) -> Execution | Problem | None:
    if response.status_code == 200:
        response_200 = Execution.from_dict(response.json())

        return response_200

    if response.status_code == 201:
        response_201 = Execution.from_dict(response.json())

        return response_201

    if response.status_code == 400:
        response_400 = Problem.from_dict(response.json())

        return response_400

    if response.status_code == 401:
        response_401 = Problem.from_dict(response.json())

        return response_401

    if response.status_code == 403:
        response_403 = Problem.from_dict(response.json())

        return response_403

    if response.status_code == 404:
        response_404 = Problem.from_dict(response.json())

        return response_404

    if response.status_code == 409:
        response_409 = Problem.from_dict(response.json())

        return response_409

    if response.status_code == 413:
        response_413 = Problem.from_dict(response.json())

        return response_413

    if response.status_code == 415:
        response_415 = Problem.from_dict(response.json())

        return response_415

    if response.status_code == 422:
        response_422 = Problem.from_dict(response.json())

        return response_422

    if response.status_code == 503:
        response_503 = Problem.from_dict(response.json())

        return response_503

    if client.raise_on_unexpected_status:
        raise errors.UnexpectedStatus(response.status_code, response.content)
    else:
        return None


def _build_response(*, client: AuthenticatedClient | Client, response: httpx.Response) -> Response[Execution | Problem]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
    body: ExecutionReport,
) -> Response[Execution | Problem]:
    """Store an execution record of an approved job.

    Args:
        id (str):
        body (ExecutionReport): `POST /v1/jobs/{id}/executions`: what happened on the rig.
            Example: {'events': [{'kind': 'started', 't': 0.0}, {'kind': 'finished', 't': 1.3}],
            'plan_sha256': '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig':
            'rig-1', 'samples': [{'current': [0.1, 0.12], 'input': 4, 't': [0.0, 0.005]}], 'status':
            'completed'}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[Execution | Problem]
    """

    kwargs = _get_kwargs(
        id=id,
        body=body,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    id: str,
    *,
    client: AuthenticatedClient,
    body: ExecutionReport,
) -> Execution | Problem | None:
    """Store an execution record of an approved job.

    Args:
        id (str):
        body (ExecutionReport): `POST /v1/jobs/{id}/executions`: what happened on the rig.
            Example: {'events': [{'kind': 'started', 't': 0.0}, {'kind': 'finished', 't': 1.3}],
            'plan_sha256': '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig':
            'rig-1', 'samples': [{'current': [0.1, 0.12], 'input': 4, 't': [0.0, 0.005]}], 'status':
            'completed'}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Execution | Problem
    """

    return sync_detailed(
        id=id,
        client=client,
        body=body,
    ).parsed


async def asyncio_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
    body: ExecutionReport,
) -> Response[Execution | Problem]:
    """Store an execution record of an approved job.

    Args:
        id (str):
        body (ExecutionReport): `POST /v1/jobs/{id}/executions`: what happened on the rig.
            Example: {'events': [{'kind': 'started', 't': 0.0}, {'kind': 'finished', 't': 1.3}],
            'plan_sha256': '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig':
            'rig-1', 'samples': [{'current': [0.1, 0.12], 'input': 4, 't': [0.0, 0.005]}], 'status':
            'completed'}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[Execution | Problem]
    """

    kwargs = _get_kwargs(
        id=id,
        body=body,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    id: str,
    *,
    client: AuthenticatedClient,
    body: ExecutionReport,
) -> Execution | Problem | None:
    """Store an execution record of an approved job.

    Args:
        id (str):
        body (ExecutionReport): `POST /v1/jobs/{id}/executions`: what happened on the rig.
            Example: {'events': [{'kind': 'started', 't': 0.0}, {'kind': 'finished', 't': 1.3}],
            'plan_sha256': '9f2c0e1d6b0c4f4e8a0d2b7d1c9e3f5a6b7c8d9e0f1a2b3c4d5e6f708192a3b4', 'rig':
            'rig-1', 'samples': [{'current': [0.1, 0.12], 'input': 4, 't': [0.0, 0.005]}], 'status':
            'completed'}.

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Execution | Problem
    """

    return (
        await asyncio_detailed(
            id=id,
            client=client,
            body=body,
        )
    ).parsed
